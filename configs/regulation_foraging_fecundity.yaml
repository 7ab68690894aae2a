# Beyond the paper (configs/README.md, "Beyond the paper"): two operators
# combined on the paper's energy family with proximity pairing instead of
# zones, the candidate that closes the extinction branch as well as the
# explosion branch.
# - Foraging: 20 energy per metre walked in the window, at most 10 a
#   generation, against a depletion of 5: a robot that walks 0.25 m a
#   window breaks even, a good walker outlives any idle one. No mating
#   threshold: every robot may mate (a threshold empties the pool of mates
#   while nobody walks yet, and the population dies out).
# - Density-dependent fecundity: a pair has 2 max(0, 1 - rho / K)
#   offspring, rho the mates' mean local density (sigma 3 m), K = 2.5 at 20
#   robots: births stop where robots crowd, which bounds the population.
# - Short reserves (E0 20, mating cost 5): the idle die within a few
#   generations, so the population turns over and selection acts.
# - Proximity pairing within 5 m: a robot finds a mate among its
#   neighbours however few robots are left (offspring are born within 3 m
#   of a parent), where zones leave sparse populations without matings.
# This file is the paper's scale (30 robots, 60 s, 100 generations), with
# the values measured at this machine's scale rescaled to it: 60 s windows
# walk 3x the metres, so 20/3 energy per metre; 30 robots on the same
# arena are 1.5x as dense, so K = 3.75. The machine-scale grid
# (configs/sweeps/regulation_foraging_fecundity.yaml) sets the measured
# values back.
name: regulation_foraging_fecundity
generations: 100
population: {initial: 30, min: 1, max: 100}
window: {duration_s: 60, bias: nearest_neighbor}   # evaluation 60 s too
pairing: {method: proximity, radius: 5.0}
reproduction: {offspring_per_pair: 2, spawn_radius: 3.0}
energy: {enabled: true, initial: 20, depletion: 5, mating_cost: 5}
death: {method: energy, density: {sigma: 3.0}}
regulation:
  foraging: {enabled: true, gain_per_m: 6.666666666666667, max_gain: 10, mating_threshold: 0}
  fecundity: {enabled: true, capacity: 3.75}
