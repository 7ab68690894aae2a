# Baseline, spatially neutral control (docs/method.md section 9): random pairing,
# fitness-based death, 50 generations, 30 s window, r_pair 100 m, r_spawn 2 m.
# The study runs 10 seeds: --seed 1 .. --seed 10.
name: baseline_random
generations: 50
population: {initial: 30, min: 1, max: 100}   # extinct at 0 after death, exploded at >= 100 after reproduction
window: {duration_s: 30, bias: none}   # the isolated evaluation is as long (docs/method.md section 6, 8)
pairing: {method: random, radius: 100}
reproduction: {offspring_per_pair: 2, spawn_radius: 2.0}
death: {method: fitness}
