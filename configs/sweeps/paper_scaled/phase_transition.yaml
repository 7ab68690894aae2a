# The phase-transition family at this machine's scale (docs/reproduction.md):
# what decides the dynamics is kept (30 robots, 60 s windows and 60 s
# evaluations, 100 generations, mating cost 25, the paper's radii), the
# seeds are cut to 1 and the zone counts to 9, 13 and 17. Four arms, each
# over the three zone counts:
#   the method             (zones 2.0 m, centres >= 4.0 m apart)
#   compat.reference_loop  (the authors' generation order)
#   zones.radius 2.5       (the authors' config file's radius, spacing kept
#                           at 4 m: 5 m does not fit 17 zones)
#   zones.min_distance 0   (free placement: zones may overlap)
# 4 x 3 x 1 = 12 runs.
#   spatial-ee sweep configs/sweeps/paper_scaled/phase_transition.yaml --out sweeps/paper_scaled/phase_transition
#   spatial-ee analyze sweeps/paper_scaled/phase_transition --axis zones.count
name: paper_scaled_phase_transition
base: ../../event_zones_assigned_energy.yaml
set:
  energy.mating_cost: 25
axes:
  zones.count: [9, 13, 17]
  compat.reference_loop: [false, true]
  zones.radius: [2.0, 2.5]
  zones.min_distance: [4.0, 0.0]
# One change from the method per arm.
exclude:
  - {compat.reference_loop: true, zones.radius: 2.5}
  - {compat.reference_loop: true, zones.min_distance: 0.0}
  - {zones.radius: 2.5, zones.min_distance: 0.0}
seeds: 1
