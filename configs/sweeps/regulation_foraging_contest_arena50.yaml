# Beyond the paper: operator 6 where local and global density differ. The
# contest grid (regulation_foraging_contest.yaml) in a 50 m x 50 m torus:
# the same 20 founders spread over 4x the area, and offspring spawn within
# 3 m of a parent, so robots crowd in families while the arena's mean
# density stays low. Its twin regulation_foraging_contest_arena50_truncation
# is fitness death at the size this grid settles at.
#   spatial-ee sweep configs/sweeps/regulation_foraging_contest_arena50.yaml --out sweeps/regulation_foraging_contest_arena50
name: regulation_foraging_contest_arena50
base: ../regulation_foraging_contest.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.contest.capacity: 2.0
  world.width: 50
  world.height: 50
seeds: 6
