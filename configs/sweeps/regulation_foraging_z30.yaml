# The same grid as regulation_foraging.yaml with 30 zones (min_distance 3.5 m so
# 30 zones fit), the zone count at which 20 robots meet in zones about as
# often as the paper's 30 robots at 15 zones (matings per generation go with
# zones x robots^2): the machine-scale family near the bistable point.
#   spatial-ee sweep configs/sweeps/regulation_foraging_z30.yaml --out sweeps/regulation_foraging_z30
#   spatial-ee analyze sweeps/regulation_foraging_z30 --target 20 --reference sweeps/regulation_reference_fitness
name: regulation_foraging_z30
base: ../regulation_foraging.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  zones.count: 30
  zones.min_distance: 3.5
  energy.mating_cost: 25
seeds: 6
