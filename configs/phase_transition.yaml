# Phase transition (docs/method.md section 9): the event-driven zone setup at mating
# cost 25, swept over zones.count = 9 .. 17 with many seeds each. The order
# parameter phi = (explosions - extinctions) / runs per zone count, and the
# critical zone count n_c where phi crosses 0, come from the summaries.
name: phase_transition
generations: 100
population: {initial: 30, min: 1, max: 100}   # extinct at 0 after death, exploded at >= 100 after reproduction
window: {duration_s: 60, bias: assigned_zone}   # evaluation 60 s too (docs/method.md section 6, 8)
pairing: {method: zones, radius: 10}
zones: {count: 13, radius: 2.0, min_distance: 4.0, relocation: event}   # event-driven: the paper's default
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
energy: {enabled: true, initial: 100, depletion: 5, mating_cost: 25}
death: {method: energy}
