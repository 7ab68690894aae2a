# Baseline with spatial parent selection (docs/method.md section 9): proximity pairing
# within r_pair = 100 m, fitness-based death, 50 generations, 30 s window,
# r_spawn 2 m. Compare with baseline_random.yaml over seeds 1..10.
name: baseline_proximity
generations: 50
population: {initial: 30, min: 1, max: 100}   # extinct at 0 after death, exploded at >= 100 after reproduction
window: {duration_s: 30, bias: none}   # the isolated evaluation is as long (docs/method.md section 6, 8)
pairing: {method: proximity, radius: 100}
reproduction: {offspring_per_pair: 2, spawn_radius: 2.0}
death: {method: fitness}
