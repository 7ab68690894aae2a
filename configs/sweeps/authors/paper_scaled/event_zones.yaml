# The authors' profile on the event-zone family at this machine's scale
# (docs/reproduction.md): zone counts 9, 11, 13, 15, 17 x costs 10, 25, 50
# x 2 seeds = 30 runs of up to 100 generations, 30 robots, 60 s; the
# method's arm is ../../paper_scaled/event_zones.yaml.
#   spatial-ee sweep configs/sweeps/authors/paper_scaled/event_zones.yaml --out sweeps/authors/paper_scaled/event_zones
#   spatial-ee analyze sweeps/authors/paper_scaled/event_zones --pool energy.mating_cost
name: authors_paper_scaled_event_zones
base: ../../../event_zones_assigned_energy.yaml
set:
  compat.profile: authors
axes:
  zones.count: [9, 11, 13, 15, 17]
  energy.mating_cost: [10, 25, 50]
seeds: 2
