# Mating zones + probabilistic age death at this machine's scale
# (docs/reproduction.md): 30 robots, 60 s windows and evaluations, 100
# generations, zones 2 m; the corners of the paper's grid, zone counts
# {5, 20} x age_max {10, 35} (35: the authors' value), 1 seed each of its
# 48: 4 runs.
#   spatial-ee sweep configs/sweeps/paper_scaled/zones_probabilistic_age.yaml --out sweeps/paper_scaled/zones_probabilistic_age
#   spatial-ee analyze sweeps/paper_scaled/zones_probabilistic_age
name: paper_scaled_zones_probabilistic_age
base: ../../zones_probabilistic_age.yaml
axes:
  zones.count: [5, 20]
  death.age_max: [10, 35]
seeds: 1
