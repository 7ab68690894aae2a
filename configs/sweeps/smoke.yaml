# Smoke sweep: a tiny grid to try `spatial-ee sweep` (under a minute on 2
# cores): the event-zone energy family shrunk to 10 geckos, 4 generations,
# 2 s evaluations and 6 s mating windows; 2 zone counts x 2 seeds = 4 runs.
#   spatial-ee sweep configs/sweeps/smoke.yaml --out sweeps/smoke
name: smoke
base: ../event_zones_assigned_energy.yaml
set:
  generations: 4
  population.initial: 10
  evaluation.duration_s: 2.0
  window.duration_s: 6.0
  window.decimation: 10
  zones.radius: 6.0
axes:
  zones.count: [2, 3]
seeds: 2
