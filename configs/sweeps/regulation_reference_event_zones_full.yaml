# Beyond the paper, the paper's bistable reference: event zones + energy death, 15 zones, mating cost 25, at the paper's scale
# (30 robots, 60 s windows and evaluations, 100 generations, 48 seeds,
# N* = 30): a cluster's job (--backend slurm).
name: regulation_reference_event_zones_full
base: ../event_zones_assigned_energy.yaml
set:
  zones.count: 15
  energy.mating_cost: 25
seeds: 48
