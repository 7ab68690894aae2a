# Beyond the paper: operator 6 held against plain truncation. The
# contest grid (regulation_foraging_contest.yaml: foraging + contest by
# fitness, K = 2, 20 robots, 20 s, 40 generations, 6 seeds) with the
# contest replaced by fitness death keeping the size the contest settles
# at (22: the contest grid's median population over generations 20-40,
# measured on this commit, docs/reproduction.md), same seeds. With sigma
# 3 m in a 25 m torus a robot's local density is close to a rescaled head
# count; if the contest is "keep the N fittest" with N set by K, these runs
# end like the contest's.
#   spatial-ee sweep configs/sweeps/regulation_foraging_contest_truncation.yaml --out sweeps/regulation_foraging_contest_truncation
name: regulation_foraging_contest_truncation
base: ../regulation_foraging_contest.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.contest.enabled: false
  death.method: fitness
  death.keep: 22
seeds: 6
