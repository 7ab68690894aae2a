# Beyond the paper (configs/README.md, "Beyond the paper", operator 6):
# contest competition with foraging, on proximity pairing. The family of
# operator 5 (regulation_foraging_fecundity.yaml) with its fecundity rule
# replaced by a contest after death selection:
# - Every pair has its 2 offspring: births are not regulated, so the
#   population turns over fast (a newborn for every robot or so each
#   generation at this machine's scale).
# - Contest: the survivors, lowest fitness first, each die while their
#   local density (sigma 3 m, the newborns counted) is above K = 2 at 20
#   robots: a crowd thins from its least fit until every robot in it has
#   room. The rule is local (a robot only meets the robots around it) and
#   it is what bounds the population: the arena has room for so many.
# - Foraging and energy death as in operator 5 (20 energy per metre
#   walked, at most 10 a generation, E0 20, depletion 5, mating cost 5):
#   a robot that stops walking dies wherever it is.
# - Proximity pairing within 5 m, nearest-neighbour bias: a family always
#   finds mates (the extinction branch of the paper's bistability).
# This file is the paper's scale (30 robots, 60 s, 100 generations), with
# the values measured at this machine's scale rescaled to it: 60 s windows
# walk 3x the metres, so 20/3 energy per metre; 30 robots on the same
# arena are 1.5x as dense, so K = 3. The machine-scale grid
# (configs/sweeps/regulation_foraging_contest.yaml) sets the measured
# values back.
name: regulation_foraging_contest
generations: 100
population: {initial: 30, min: 1, max: 100}
window: {duration_s: 60, bias: nearest_neighbor}   # evaluation 60 s too
pairing: {method: proximity, radius: 5.0}
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
energy: {enabled: true, initial: 20, depletion: 5, mating_cost: 5}
death: {method: energy, density: {sigma: 3.0}}
regulation:
  foraging: {enabled: true, gain_per_m: 6.666666666666667, max_gain: 10, mating_threshold: 0}
  contest: {enabled: true, capacity: 3.0, by: fitness}
