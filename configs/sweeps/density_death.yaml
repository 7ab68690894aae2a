# Density death (docs/method.md section 9) on the event-zone setup (event zones,
# assigned-zone bias, density death in place of energy death): zones
# {13, 15} x rho_c {3, 5, 7}, 45 seeds each: 2 x 3 x 45 = 270 runs. The
# nearest-zone bias is density_death_nearest_zone.yaml.
name: density_death
base: ../density_death.yaml
axes:
  zones.count: [13, 15]
  death.density.rho_c: [3.0, 5.0, 7.0]
seeds: 45
