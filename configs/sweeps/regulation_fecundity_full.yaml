# Beyond the paper, the fecundity operator, at the paper's scale
# (30 robots, 60 s windows and evaluations, 100 generations, 48 seeds,
# N* = 30): a cluster's job (--backend slurm).
name: regulation_fecundity_full
base: ../regulation_fecundity.yaml
seeds: 48
