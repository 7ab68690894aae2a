# Quickstart: a small spatial run that finishes in about two minutes on a
# 2-core machine and shows evolution happening (best and mean fitness rise).
# 16 geckos, proximity pairing within 10 m, fitness-based death, distance
# fitness from 10 s isolated evaluations, 20 s mating windows (controllers
# stepped every 10 physics steps in the window, 50 Hz). Shorter than the
# paper on purpose: the method's default evaluation would be as long as the
# window (20 s here), and the paper's windows are 30 s and 60 s.
# Every key not given here takes its default (see configs/README.md).
name: quickstart
seed: 1
generations: 30
population:
  initial: 16
  min: 1
  max: 100
evaluation:
  duration_s: 10
  fitness: distance
window:
  duration_s: 20
  bias: nearest_neighbor
  decimation: 10          # controllers at 50 Hz: the lockstep over DDS stays quick
pairing:
  method: proximity
  radius: 10
reproduction:
  offspring_per_pair: 2
  spawn_radius: 3
death:
  method: fitness
