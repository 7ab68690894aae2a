# Energy death + proximity pairing + nearest-neighbour bias (docs/method.md section 9).
# Robots walk toward their nearest neighbour and pair with the nearest
# unpaired neighbour within r_pair inside the mating zones (proximity pairing
# restricted to zones: pairing.method zones). E0 = 100, depletion 5 per
# generation, each parent pays 25 per mating; a robot dies at E <= 0.
# Grid: pairing.radius in {1.5, 2.0} m x zones.count; plain proximity
# pairing without zones is the variant grid
# sweeps/energy_proximity_nn_no_zones.yaml.
name: energy_proximity_nn
generations: 100
population: {initial: 30, min: 1, max: 100}   # extinct at 0 after death, exploded at >= 100 after reproduction
window: {duration_s: 60, bias: nearest_neighbor}   # evaluation 60 s too (docs/method.md section 6, 8)
pairing: {method: zones, radius: 1.5}
zones: {count: 10, radius: 2.0, min_distance: 4.0, relocation: event}   # event-driven: the paper's default
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
energy: {enabled: true, initial: 100, depletion: 5, mating_cost: 25}
death: {method: energy}
