# Beyond the paper, the stable, non-spatial reference: fitness-based death (baseline, proximity pairing), at the paper's scale
# (30 robots, 60 s windows and evaluations, 100 generations, 48 seeds,
# N* = 30): a cluster's job (--backend slurm).
name: regulation_reference_fitness_full
base: ../baseline_proximity.yaml
set:
  window.duration_s: 60
  evaluation.duration_s: 60
  generations: 100
seeds: 48
