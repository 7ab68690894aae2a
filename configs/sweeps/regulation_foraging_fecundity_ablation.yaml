# The ablation of regulation_foraging_fecundity.yaml at the same scale
# (20 robots, 20 s, 40 generations, 6 seeds): each operator alone and
# neither (the energy family on proximity pairing within 5 m), so the
# table can say what each one does. The cell with both is the main grid.
#   spatial-ee sweep configs/sweeps/regulation_foraging_fecundity_ablation.yaml --out sweeps/regulation_foraging_fecundity_ablation
#   spatial-ee analyze sweeps/regulation_foraging_fecundity_ablation --target 20 --reference sweeps/regulation_reference_fitness
name: regulation_foraging_fecundity_ablation
base: ../regulation_foraging_fecundity.yaml
set:
  population.initial: 20
  window.duration_s: 20
  evaluation.duration_s: 20
  generations: 40
  regulation.foraging.gain_per_m: 20
  regulation.fecundity.capacity: 2.5
axes:
  regulation.foraging.enabled: [false, true]
  regulation.fecundity.enabled: [false, true]
exclude: [{regulation.foraging.enabled: true, regulation.fecundity.enabled: true}]
seeds: 6
