# Beyond the paper (configs/README.md, "Beyond the paper"): the paper's
# event-zone energy family at 15 zones and mating cost 25, which is
# bistable (extinction or explosion), with one regulation operator added.
# Homeostatic control (the non-embodied reference): a PI controller on the
# population size sets the mating cost each generation toward N* = 30.
# Grids: configs/sweeps/regulation_homeostasis.yaml (this machine's scale) and
# configs/sweeps/regulation_homeostasis_full.yaml (the paper's scale, for a cluster).
name: regulation_homeostasis
generations: 100
population: {initial: 30, min: 1, max: 100}
window: {duration_s: 60, bias: assigned_zone}   # evaluation 60 s too
pairing: {method: zones, radius: 10}
zones: {count: 15, radius: 2.0, min_distance: 4.0, relocation: event}
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
energy: {enabled: true, initial: 100, depletion: 5, mating_cost: 25}
death: {method: energy}
regulation:
  homeostasis: {enabled: true, target: 30, kp: 1.0, ki: 0.1, min_cost: 0, max_cost: 100}
