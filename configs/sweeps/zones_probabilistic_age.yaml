# Mating zones + probabilistic age death (docs/method.md section 9): zone count
# {5, 10, 15, 20} x age_max {10, 20, 35, 50}, 48 seeds each: 4 x 4 x 48 =
# 768 runs. P(death) = min(age / age_max, 1); 35 is the authors' own
# age_max, the only one the paper shows.
name: zones_probabilistic_age
base: ../zones_probabilistic_age.yaml
axes:
  zones.count: [5, 10, 15, 20]
  death.age_max: [10, 20, 35, 50]
seeds: 48
