# Bench sweep: the grid `spatial-ee-bench sweep` runs by default. Every run
# does the same work (fitness-based death keeps the population at 10, so no
# run ends early by extinction or explosion), and 8 runs split evenly over
# 1 or 2 workers: the speedup measures the pool, not which run drew a short
# straw. A run is about 4 s of CPU, each generation a few hundred ms of it
# between two record syncs.
#   spatial-ee-bench sweep [--grid configs/sweeps/bench.yaml]
name: bench
base: ../baseline_random.yaml
set:
  generations: 4
  population.initial: 10
  evaluation.duration_s: 4.0
  window.duration_s: 4.0
  window.decimation: 10
axes:
  pairing.method: [random, proximity]
seeds: 4
