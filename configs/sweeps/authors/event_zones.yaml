# The event-zone family as the authors' code runs it (compat.profile:
# authors, configs/README.md) on the paper's grid: zone counts 9..17 x
# mating cost {10, 25, 50}, 48 seeds (the method grid's 9, 11, 13, 15, 17), 30 robots, 60 s windows and
# evaluations, 100 generations: 720 runs, the cluster's job
# (docs/reproduction.md). The method's twin is ../event_zones_assigned_energy.yaml.
#   spatial-ee sweep configs/sweeps/authors/event_zones.yaml --out sweeps/authors/event_zones
#   spatial-ee analyze sweeps/authors/event_zones --pool energy.mating_cost
name: authors_event_zones
base: ../../event_zones_assigned_energy.yaml
set:
  compat.profile: authors
axes:
  zones.count: [9, 11, 13, 15, 17]
  energy.mating_cost: [10, 25, 50]
seeds: 48
