# Mating zones and probabilistic age death as the authors' code runs them
# (`grid_probAge_event_based.yaml`, base
# `eventDriven_matingZone_assignedMating_probAge` of `run_experiments.py`):
# event-driven zones of 2 m spaced 4 m, the assigned-zone bias (the
# method's family uses the nearest-zone bias), zone pairing, P(death) =
# min(age / age_max, 1), age_max {15, 25, 35} x zone counts {5, 10, 15,
# 20}, 5 runs each (here seeds 1-5), 30 robots, 60 s, 100 generations,
# under the authors' profile: 60 runs.
#   spatial-ee sweep configs/sweeps/authors/probabilistic_age.yaml --out sweeps/authors/probabilistic_age
#   spatial-ee analyze sweeps/authors/probabilistic_age
name: authors_probabilistic_age
base: ../../zones_probabilistic_age.yaml
set:
  compat.profile: authors
  window.bias: assigned_zone
axes:
  death.age_max: [15, 25, 35]
  zones.count: [5, 10, 15, 20]
seeds: 5
