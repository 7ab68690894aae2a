# The factorial ablation of the authors' profile (compat.profile: authors,
# configs/README.md) at this machine's scale (docs/reproduction.md): the
# event-zone family (assigned-zone bias, event-driven zones, energy death),
# cost 25, 30 robots, 60 s windows and evaluations, 40 generations, zones
# 9 and 17, 2 seeds. Eleven arms, each over both zone counts: the method,
# each difference of the authors' code alone, and the whole profile.
# compat.neighbor_dead_zone (no nearest-neighbour bias in this family) and
# compat.last_generation_window_only (it changes generation 40 alone) are
# no arms of their own; the profile's arm holds them.
# 11 x 2 x 2 = 44 runs.
#   spatial-ee sweep configs/sweeps/authors/ablation.yaml --out sweeps/authors/ablation
#   spatial-ee analyze sweeps/authors/ablation
name: authors_ablation
base: ../../event_zones_assigned_energy.yaml
set:
  energy.mating_cost: 25
  generations: 40
arms:
  method: {}
  reference_loop: {compat.reference_loop: true}
  yaw_zero: {compat.window_yaw_zero: true}
  core_position: {compat.core_geom_position: true}
  spawn_drop: {compat.spawn_height: 0.237}
  reassign: {compat.reassign_on_relocation: true}
  box_zones: {zones.placement: box}
  spawn_at_radius: {reproduction.spawn_at_radius: true}
  qpos_inputs: {substrate.joint_input_order: qpos}
  drop_evaluation: {evaluation.fitness: drop_directional, evaluation.w_progress: 0.5}
  profile: {compat.profile: authors}
axes:
  zones.count: [9, 17]
seeds: 2
