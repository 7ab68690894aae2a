# The authors' probabilistic-age family (../probabilistic_age.yaml) at
# this machine's scale: the corners age_max 15, 35 x zones 5, 20, 1 seed =
# 4 runs.
#   spatial-ee sweep configs/sweeps/authors/paper_scaled/probabilistic_age.yaml --out sweeps/authors/paper_scaled/probabilistic_age
#   spatial-ee analyze sweeps/authors/paper_scaled/probabilistic_age
name: authors_paper_scaled_probabilistic_age
base: ../../../zones_probabilistic_age.yaml
set:
  compat.profile: authors
  window.bias: assigned_zone
axes:
  death.age_max: [15, 35]
  zones.count: [5, 20]
seeds: 1
