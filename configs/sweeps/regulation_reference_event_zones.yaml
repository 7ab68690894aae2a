# Beyond the paper, the paper's bistable reference: event zones + energy death, 15 zones, mating cost 25, at the scale of
# one 2-core machine: 20 robots, 20 s windows and evaluations, 40
# generations, 6 seeds (N* = 20). The success test of configs/README.md
# ("Beyond the paper") reads these runs:
#   spatial-ee sweep configs/sweeps/regulation_reference_event_zones.yaml --out sweeps/regulation_reference_event_zones
#   spatial-ee analyze sweeps/regulation_reference_event_zones
name: regulation_reference_event_zones
base: ../event_zones_assigned_energy.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  zones.count: 15
  energy.mating_cost: 25
seeds: 6
