# The energy-zone grid file of the authors' code
# (`grid_energyBased_event_based.yaml` with its base experiment
# `eventDriven_matingZone_assignedMating_energyBased` of
# `run_experiments.py`): event-driven zones, assigned-zone bias, energy
# death with E0 100 and depletion 5, zone counts {5, 10, 15, 20} x mating
# cost {10, 20, 30, 40, 50}, 3 runs each (their seeds came from the clock;
# here seeds 1-3), 30 robots, 60 s, 100 generations, under the authors'
# profile: 60 runs.
#   spatial-ee sweep configs/sweeps/authors/event_zones_code_grid.yaml --out sweeps/authors/event_zones_code_grid
#   spatial-ee analyze sweeps/authors/event_zones_code_grid --pool energy.mating_cost
name: authors_event_zones_code_grid
base: ../../event_zones_assigned_energy.yaml
set:
  compat.profile: authors
axes:
  zones.count: [5, 10, 15, 20]
  energy.mating_cost: [10, 20, 30, 40, 50]
seeds: 3
