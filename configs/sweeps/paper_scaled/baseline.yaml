# The baseline table at this machine's scale (docs/reproduction.md): random
# vs proximity pairing, fitness death, 30 robots, 30 s windows and
# evaluations, 50 generations, r_pair 100 m, as the paper; 3 seeds of its
# 10: 2 x 3 = 6 runs.
#   spatial-ee sweep configs/sweeps/paper_scaled/baseline.yaml --out sweeps/paper_scaled/baseline
#   spatial-ee analyze sweeps/paper_scaled/baseline
name: paper_scaled_baseline
base: ../../baseline_random.yaml
axes:
  pairing.method: [random, proximity]
seeds: 3
