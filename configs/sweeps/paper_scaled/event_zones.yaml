# Event-driven zones + assigned-zone bias + energy death at this machine's
# scale (docs/reproduction.md): 30 robots, 60 s windows and evaluations, 100
# generations, the paper's costs {10, 25, 50} and radii; zone counts 9, 13
# and 17 of the paper's 9..17, 2 seeds: 3 x 3 x 2 = 18 runs. The headline
# order parameter pools the three costs at each zone count:
#   spatial-ee sweep configs/sweeps/paper_scaled/event_zones.yaml --out sweeps/paper_scaled/event_zones
#   spatial-ee analyze sweeps/paper_scaled/event_zones --pool energy.mating_cost
name: paper_scaled_event_zones
base: ../../event_zones_assigned_energy.yaml
axes:
  zones.count: [9, 13, 17]
  energy.mating_cost: [10, 25, 50]
seeds: 2
