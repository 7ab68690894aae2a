# Mating zones + probabilistic age death (docs/method.md section 9). Only robots
# within 2 m of a zone centre may mate (proximity pairing inside each zone);
# P(death) = min(age / age_max, 1). Robots are biased toward the nearest
# zone. Grid of the study: zones.count in {5, 10, 15, 20} x death.age_max,
# 48 seeds each, e.g. --set zones.count=15 --set death.age_max=20 --seed 3.
# age_max 35 is the authors' own value (the only one the paper shows).
name: zones_probabilistic_age
generations: 100
population: {initial: 30, min: 1, max: 100}   # extinct at 0 after death, exploded at >= 100 after reproduction
window: {duration_s: 60, bias: nearest_zone}   # evaluation 60 s too (docs/method.md section 6, 8)
pairing: {method: zones, radius: 10}
zones: {count: 10, radius: 2.0, min_distance: 4.0, relocation: event}   # event-driven: the paper's default
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
death: {method: probabilistic_age, age_max: 35}
