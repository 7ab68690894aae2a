# The nearest-neighbour family as the authors' code runs it
# (`grid_nearest_neighbor_energyCost.yaml`, base
# `nearest_neighbor_energyCost` of `run_experiments.py`): plain proximity
# pairing with no mating zones at all, nearest-neighbour bias, energy
# death with E0 100 and depletion 10 a generation, mating cost {10, 20,
# 30, 40, 50} x r_pair {1.5, 2.0}, 5 runs each (here seeds 1-5), 30
# robots, 60 s, 100 generations, under the authors' profile: 50 runs. The
# method's family (zones, depletion 5, cost 25) is ../energy_proximity_nn.yaml.
#   spatial-ee sweep configs/sweeps/authors/nearest_neighbor.yaml --out sweeps/authors/nearest_neighbor
#   spatial-ee analyze sweeps/authors/nearest_neighbor
name: authors_nearest_neighbor
base: ../../energy_proximity_nn.yaml
set:
  compat.profile: authors
  pairing.method: proximity
  zones.count: 0
  energy.depletion: 10
axes:
  energy.mating_cost: [10, 20, 30, 40, 50]
  pairing.radius: [1.5, 2.0]
seeds: 5
