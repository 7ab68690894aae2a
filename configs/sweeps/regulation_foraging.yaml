# Beyond the paper, the foraging operator, at the scale of
# one 2-core machine: 20 robots, 20 s windows and evaluations, 40
# generations, 6 seeds (N* = 20). The success test of configs/README.md
# ("Beyond the paper") reads these runs:
#   spatial-ee sweep configs/sweeps/regulation_foraging.yaml --out sweeps/regulation_foraging
#   spatial-ee analyze sweeps/regulation_foraging
name: regulation_foraging
base: ../regulation_foraging.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
seeds: 6
