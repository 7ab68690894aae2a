# Beyond the paper, contest competition (by fitness) with foraging on
# proximity pairing, at the paper's scale (30 robots, 60 s windows and
# evaluations, 100 generations, 48 seeds, N* = 30): a cluster's job
# (--backend slurm). The base config holds the machine-scale values
# rescaled to 60 s and 30 robots (its header says how); not run yet.
name: regulation_foraging_contest_full
base: ../regulation_foraging_contest.yaml
seeds: 48
