# Baseline (docs/method.md section 9): random vs proximity pairing, fitness-based
# death, 50 generations, 30 s windows, r_pair 100 m; 10 seeds each.
# baseline_proximity.yaml is baseline_random.yaml with pairing.method
# proximity, so the two arms are one axis here: 2 cells x 10 seeds = 20 runs.
name: baseline
base: ../baseline_random.yaml
axes:
  pairing.method: [random, proximity]
seeds: 10
