# The ablation of regulation_foraging_contest.yaml at the same scale (20
# robots, 20 s, 40 generations, 6 seeds): the contest by fitness without
# foraging, so energy only runs down (E0 20, depletion 5, 5 a mating) and
# every robot dies within 4 generations. (Without the contest the family
# is regulation_foraging_fecundity_ablation's foraging-alone cell, which
# explodes.)
#   spatial-ee sweep configs/sweeps/regulation_foraging_contest_ablation.yaml --out sweeps/regulation_foraging_contest_ablation
#   spatial-ee analyze sweeps/regulation_foraging_contest_ablation --target 20 --reference sweeps/regulation_reference_fitness
name: regulation_foraging_contest_ablation
base: ../regulation_foraging_contest.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.contest.capacity: 2.0
axes:
  regulation.foraging.enabled: [false]
seeds: 6
