# Beyond the paper: the twin of regulation_foraging_contest_arena50.yaml
# with the contest replaced by fitness death keeping the size the contest
# settles at in the 50 m arena (its median population over generations
# 20-40, measured on this commit, docs/reproduction.md), same seeds.
#   spatial-ee sweep configs/sweeps/regulation_foraging_contest_arena50_truncation.yaml --out sweeps/regulation_foraging_contest_arena50_truncation
name: regulation_foraging_contest_arena50_truncation
base: ../regulation_foraging_contest.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.contest.enabled: false
  world.width: 50
  world.height: 50
  death.method: fitness
  death.keep: 40
seeds: 6
