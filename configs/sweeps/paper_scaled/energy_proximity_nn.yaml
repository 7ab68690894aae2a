# Energy death + proximity pairing in zones + nearest-neighbour bias at
# this machine's scale (docs/reproduction.md): 30 robots, 60 s windows and
# evaluations, 100 generations, cost 25; both pairing radii {1.5, 2.0} m at
# zone counts {5, 20}, 1 seed each: 4 runs.
#   spatial-ee sweep configs/sweeps/paper_scaled/energy_proximity_nn.yaml --out sweeps/paper_scaled/energy_proximity_nn
#   spatial-ee analyze sweeps/paper_scaled/energy_proximity_nn
name: paper_scaled_energy_proximity_nn
base: ../../energy_proximity_nn.yaml
axes:
  pairing.radius: [1.5, 2.0]
  zones.count: [5, 20]
seeds: 1
