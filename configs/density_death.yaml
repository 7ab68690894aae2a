# Density-dependent death (docs/method.md section 9), on the event-zone setup the
# phase-transition analysis came from: event-driven zones, assigned-zone
# bias and zone pairing, with density death in place of energy death (no
# energy). P(death) = p_base + p_max (1 - exp(-rho / rho_c)), rho_i =
# sum_j exp(-d_ij^2 / (2 sigma^2)). Grid: zones.count in {13, 15} x
# death.density.rho_c in {3, 5, 7}, 45 seeds each; the nearest-zone bias is
# the variant grid sweeps/density_death_nearest_zone.yaml.
name: density_death
generations: 100
population: {initial: 30, min: 1, max: 100}   # extinct at 0 after death, exploded at >= 100 after reproduction
window: {duration_s: 60, bias: assigned_zone}   # evaluation 60 s too (docs/method.md section 6, 8)
pairing: {method: zones, radius: 10}
zones: {count: 13, radius: 2.0, min_distance: 4.0, relocation: event}   # event-driven: the paper's default
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
death:
  method: density
  density: {sigma: 3.0, p_base: 0.01, p_max: 0.1, rho_c: 5.0}
