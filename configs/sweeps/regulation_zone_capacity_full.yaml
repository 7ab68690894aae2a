# Beyond the paper, the zone capacity operator, at the paper's scale
# (30 robots, 60 s windows and evaluations, 100 generations, 48 seeds,
# N* = 30): a cluster's job (--backend slurm).
name: regulation_zone_capacity_full
base: ../regulation_zone_capacity.yaml
seeds: 48
