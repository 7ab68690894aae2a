# Mating zones + probabilistic age death (SPEC section 9): zone count
# {5, 10, 15, 20} x age_max, 48 seeds each: 4 x 4 x 48 = 768 runs.
# SPEC names no age_max values; this grid spans 4..10 generations around
# the config's 5 (P(death) = min(age / age_max, 1)).
name: zones_probabilistic_age
base: ../zones_probabilistic_age.yaml
axes:
  zones.count: [5, 10, 15, 20]
  death.age_max: [4, 6, 8, 10]
seeds: 48
