# Beyond the paper, the zone capacity operator, at the scale of
# one 2-core machine: 20 robots, 20 s windows and evaluations, 40
# generations, 6 seeds (N* = 20). The success test of configs/README.md
# ("Beyond the paper") reads these runs:
#   spatial-ee sweep configs/sweeps/regulation_zone_capacity.yaml --out sweeps/regulation_zone_capacity
#   spatial-ee analyze sweeps/regulation_zone_capacity
name: regulation_zone_capacity
base: ../regulation_zone_capacity.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
seeds: 6
