# Variant of density_death.yaml: the same grid (zones {13, 15} x rho_c
# {3, 5, 7}, 45 seeds each: 270 runs) with the nearest-zone bias in place of
# the assigned-zone bias.
name: density_death_nearest_zone
base: ../density_death.yaml
set:
  window.bias: nearest_zone
axes:
  zones.count: [13, 15]
  death.density.rho_c: [3.0, 5.0, 7.0]
seeds: 45
