# Event-driven zones + assigned-zone bias + energy death (docs/method.md section 9).
# Each robot is assigned a random zone at birth and is steered toward it; a
# zone moves to a new random place right after a mating happened in it.
# Grid: zones.count x energy.mating_cost in {10, 25, 50}, 48 seeds each.
name: event_zones_assigned_energy
generations: 100
population: {initial: 30, min: 1, max: 100}   # extinct at 0 after death, exploded at >= 100 after reproduction
window: {duration_s: 60, bias: assigned_zone}   # evaluation 60 s too (docs/method.md section 6, 8)
pairing: {method: zones, radius: 10}
zones: {count: 13, radius: 2.0, min_distance: 4.0, relocation: event}   # event-driven: the paper's default
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
energy: {enabled: true, initial: 100, depletion: 5, mating_cost: 25}
death: {method: energy}
