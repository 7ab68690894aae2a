# Beyond the paper, contest competition (by fitness) with foraging on
# proximity pairing (operator 6), at the scale of one 2-core machine: 20
# robots, 20 s windows and evaluations, 40 generations, 6 seeds (N* = 20),
# with the values measured at this scale (20 energy per metre walked,
# K = 2). The success test of configs/README.md ("Beyond the paper") reads
# these runs:
#   spatial-ee sweep configs/sweeps/regulation_foraging_contest.yaml --out sweeps/regulation_foraging_contest
#   spatial-ee analyze sweeps/regulation_foraging_contest --target 20 --reference sweeps/regulation_reference_fitness
name: regulation_foraging_contest
base: ../regulation_foraging_contest.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.contest.capacity: 2.0
seeds: 6
