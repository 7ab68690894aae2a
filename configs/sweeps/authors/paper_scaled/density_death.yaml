# Density death under the authors' profile, the corners of the method's
# scaled grid (../../paper_scaled/density_death.yaml): zones 13, 15 x
# rho_c 3, 7, 1 seed = 4 runs. The authors' code has no density death;
# this is the method's family with their implementation's details.
#   spatial-ee sweep configs/sweeps/authors/paper_scaled/density_death.yaml --out sweeps/authors/paper_scaled/density_death
#   spatial-ee analyze sweeps/authors/paper_scaled/density_death
name: authors_paper_scaled_density_death
base: ../../../density_death.yaml
set:
  compat.profile: authors
axes:
  zones.count: [13, 15]
  death.density.rho_c: [3.0, 7.0]
seeds: 1
