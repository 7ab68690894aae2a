# Beyond the paper, foraging + density-dependent fecundity on proximity
# pairing, at the scale of one 2-core machine: 20 robots, 20 s windows and
# evaluations, 40 generations, 6 seeds (N* = 20), with the values measured
# at this scale (20 energy per metre walked, K = 2.5). The success test of
# configs/README.md ("Beyond the paper") reads these runs:
#   spatial-ee sweep configs/sweeps/regulation_foraging_fecundity.yaml --out sweeps/regulation_foraging_fecundity
#   spatial-ee analyze sweeps/regulation_foraging_fecundity --target 20 --reference sweeps/regulation_reference_fitness
name: regulation_foraging_fecundity
base: ../regulation_foraging_fecundity.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.fecundity.capacity: 2.5
seeds: 6
