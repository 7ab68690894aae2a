# Phase transition (docs/method.md section 9): mating cost 25 (in the base config),
# zone count 9..17; phi = (explosions - extinctions) / runs per zone count
# and n_c where phi crosses 0 come from the runs' summaries
# (`spatial-ee sweep status` counts the outcomes). 9 x 48 = 432 runs.
name: phase_transition
base: ../phase_transition.yaml
axes:
  zones.count: [9, 10, 11, 12, 13, 14, 15, 16, 17]
seeds: 48
