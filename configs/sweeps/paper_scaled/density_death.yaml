# Density death on the event-zone setup at this machine's scale
# (docs/reproduction.md): 30 robots, 60 s windows and evaluations, 100
# generations, zones {13, 15} x rho_c {3, 7} (the ends of the paper's
# 3..7), 1 seed each of its 45: 4 runs.
#   spatial-ee sweep configs/sweeps/paper_scaled/density_death.yaml --out sweeps/paper_scaled/density_death
#   spatial-ee analyze sweeps/paper_scaled/density_death
name: paper_scaled_density_death
base: ../../density_death.yaml
axes:
  zones.count: [13, 15]
  death.density.rho_c: [3.0, 7.0]
seeds: 1
