# Beyond the paper, the stable, non-spatial reference: fitness-based death (baseline, proximity pairing), at the scale of
# one 2-core machine: 20 robots, 20 s windows and evaluations, 40
# generations, 6 seeds (N* = 20). The success test of configs/README.md
# ("Beyond the paper") reads these runs:
#   spatial-ee sweep configs/sweeps/regulation_reference_fitness.yaml --out sweeps/regulation_reference_fitness
#   spatial-ee analyze sweeps/regulation_reference_fitness
name: regulation_reference_fitness
base: ../baseline_proximity.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
seeds: 6
