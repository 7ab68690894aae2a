# The authors' nearest-neighbour family (../nearest_neighbor.yaml) at this
# machine's scale: costs 10, 30, 50 x r_pair 1.5, 2.0 x 1 seed = 6 runs.
#   spatial-ee sweep configs/sweeps/authors/paper_scaled/nearest_neighbor.yaml --out sweeps/authors/paper_scaled/nearest_neighbor
#   spatial-ee analyze sweeps/authors/paper_scaled/nearest_neighbor
name: authors_paper_scaled_nearest_neighbor
base: ../../../energy_proximity_nn.yaml
set:
  compat.profile: authors
  pairing.method: proximity
  zones.count: 0
  energy.depletion: 10
axes:
  energy.mating_cost: [10, 30, 50]
  pairing.radius: [1.5, 2.0]
seeds: 1
