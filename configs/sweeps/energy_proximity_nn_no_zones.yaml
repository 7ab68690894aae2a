# Variant of energy_proximity_nn.yaml: energy death + nearest-neighbour
# bias with plain proximity pairing (no mating zones: every robot may mate
# with its nearest unpaired neighbour within r_pair, wherever it stands),
# at both pairing radii: 2 x 48 = 96 runs.
name: energy_proximity_nn_no_zones
base: ../energy_proximity_nn.yaml
set:
  pairing.method: proximity
  zones.count: 0
axes:
  pairing.radius: [1.5, 2.0]
seeds: 48
