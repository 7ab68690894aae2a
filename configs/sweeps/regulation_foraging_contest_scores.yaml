# What a contest compares: regulation_foraging_contest.yaml at the same
# scale (20 robots, 20 s, 40 generations, 6 seeds) with the two embodied
# scores instead of fitness: the metres walked in the window (newborns
# exempt) and the energy. The cell scored by fitness is the main grid.
#   spatial-ee sweep configs/sweeps/regulation_foraging_contest_scores.yaml --out sweeps/regulation_foraging_contest_scores
#   spatial-ee analyze sweeps/regulation_foraging_contest_scores --target 20 --reference sweeps/regulation_reference_fitness
name: regulation_foraging_contest_scores
base: ../regulation_foraging_contest.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.contest.capacity: 2.0
axes:
  regulation.contest.by: [walked, energy]
seeds: 6
