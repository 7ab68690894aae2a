# Energy death + proximity pairing + nearest-neighbour bias (docs/method.md section
# 9): pairing radius {1.5, 2.0} m x zone counts. The method gives neither the zone
# counts nor the seeds of this family; this grid takes the zone counts of
# the probabilistic-age family and 48 seeds: 2 x 4 x 48 = 384 runs.
name: energy_proximity_nn
base: ../energy_proximity_nn.yaml
axes:
  pairing.radius: [1.5, 2.0]
  zones.count: [5, 10, 15, 20]
seeds: 48
