version: 1
name: authors_ablation
grid_file: configs/sweeps/authors/ablation.yaml
base: /work/science/configs/event_zones_assigned_energy.yaml
base_config:
  name: event_zones_assigned_energy
  seed: 1
  generations: 40
  threads: 0
  world:
    width: 25.0
    height: 25.0
  population:
    initial: 30
    min: 1
    max: 100
  evaluation:
    duration_s: 60.0
    fitness: distance
    w_progress: 1.0
    target_offset:
    - 5.0
    - 0.0
    frame: world
    decimation: 1
    trajectory_interval_s: 1.0
  substrate:
    n_joints: 8
    prune_threshold: 0.2
    cpg_omega: 1.0
  variation:
    crossover_prob: 0.9
    weight_mutation_prob: 0.8
    weight_mutation_sigma: 0.5
    weight_limit: 3.0
    add_connection_prob: 0.05
    add_node_prob: 0.03
    init_weight_sigma: 3.0
    init_hidden_prob: 0.5
  window:
    duration_s: 60.0
    bias: assigned_zone
    frame: world
    decimation: 1
    actuation_delay_steps: 0
    trajectory_interval_s: 1.0
  pairing:
    method: zones
    radius: 10.0
  zones:
    count: 13
    radius: 2.0
    min_distance: 4.0
    relocation: event
    interval: 10
  reproduction:
    offspring_per_pair: 2
    spawn_radius: 3.0
  energy:
    enabled: true
    initial: 100.0
    depletion: 5.0
    mating_cost: 25.0
  death:
    method: energy
    age_max: 10.0
    density:
      sigma: 3.0
      p_base: 0.01
      p_max: 0.1
      rho_c: 5.0
  regulation:
    zone_capacity: 0
    foraging:
      enabled: false
      gain_per_m: 10.0
      max_gain: 30.0
      mating_threshold: 50.0
    fecundity:
      enabled: false
      capacity: 3.0
    homeostasis:
      enabled: false
      target: 30
      kp: 1.0
      ki: 0.1
      min_cost: 0.0
      max_cost: 100.0
    contest:
      enabled: false
      capacity: 2.0
      by: walked
  incubation:
    enabled: false
    generations: 20
    tournament: 3
    elitism: 2
  records:
    trajectories: true
    pictures: false
set:
- energy.mating_cost=25
- generations=40
axes:
- key: arm
  values:
  - method
  - reference_loop
  - yaw_zero
  - core_position
  - spawn_drop
  - reassign
  - box_zones
  - spawn_at_radius
  - qpos_inputs
  - drop_evaluation
  - profile
- key: zones.count
  values:
  - 9
  - 17
seeds:
- 1
- 2
created: 1798174250
driver: inprocess
runs:
- index: 0
  dir: arm=method,zones.count=9/seed-001
  seed: 1
  values:
  - method
  - 9
  sets:
  - zones.count=9
  cell: 0
  generations: 40
- index: 1
  dir: arm=method,zones.count=9/seed-002
  seed: 2
  values:
  - method
  - 9
  sets:
  - zones.count=9
  cell: 0
  generations: 40
- index: 2
  dir: arm=method,zones.count=17/seed-001
  seed: 1
  values:
  - method
  - 17
  sets:
  - zones.count=17
  cell: 1
  generations: 40
- index: 3
  dir: arm=method,zones.count=17/seed-002
  seed: 2
  values:
  - method
  - 17
  sets:
  - zones.count=17
  cell: 1
  generations: 40
- index: 4
  dir: arm=reference_loop,zones.count=9/seed-001
  seed: 1
  values:
  - reference_loop
  - 9
  sets:
  - compat.reference_loop=true
  - zones.count=9
  cell: 2
  generations: 40
- index: 5
  dir: arm=reference_loop,zones.count=9/seed-002
  seed: 2
  values:
  - reference_loop
  - 9
  sets:
  - compat.reference_loop=true
  - zones.count=9
  cell: 2
  generations: 40
- index: 6
  dir: arm=reference_loop,zones.count=17/seed-001
  seed: 1
  values:
  - reference_loop
  - 17
  sets:
  - compat.reference_loop=true
  - zones.count=17
  cell: 3
  generations: 40
- index: 7
  dir: arm=reference_loop,zones.count=17/seed-002
  seed: 2
  values:
  - reference_loop
  - 17
  sets:
  - compat.reference_loop=true
  - zones.count=17
  cell: 3
  generations: 40
- index: 8
  dir: arm=yaw_zero,zones.count=9/seed-001
  seed: 1
  values:
  - yaw_zero
  - 9
  sets:
  - compat.window_yaw_zero=true
  - zones.count=9
  cell: 4
  generations: 40
- index: 9
  dir: arm=yaw_zero,zones.count=9/seed-002
  seed: 2
  values:
  - yaw_zero
  - 9
  sets:
  - compat.window_yaw_zero=true
  - zones.count=9
  cell: 4
  generations: 40
- index: 10
  dir: arm=yaw_zero,zones.count=17/seed-001
  seed: 1
  values:
  - yaw_zero
  - 17
  sets:
  - compat.window_yaw_zero=true
  - zones.count=17
  cell: 5
  generations: 40
- index: 11
  dir: arm=yaw_zero,zones.count=17/seed-002
  seed: 2
  values:
  - yaw_zero
  - 17
  sets:
  - compat.window_yaw_zero=true
  - zones.count=17
  cell: 5
  generations: 40
- index: 12
  dir: arm=core_position,zones.count=9/seed-001
  seed: 1
  values:
  - core_position
  - 9
  sets:
  - compat.core_geom_position=true
  - zones.count=9
  cell: 6
  generations: 40
- index: 13
  dir: arm=core_position,zones.count=9/seed-002
  seed: 2
  values:
  - core_position
  - 9
  sets:
  - compat.core_geom_position=true
  - zones.count=9
  cell: 6
  generations: 40
- index: 14
  dir: arm=core_position,zones.count=17/seed-001
  seed: 1
  values:
  - core_position
  - 17
  sets:
  - compat.core_geom_position=true
  - zones.count=17
  cell: 7
  generations: 40
- index: 15
  dir: arm=core_position,zones.count=17/seed-002
  seed: 2
  values:
  - core_position
  - 17
  sets:
  - compat.core_geom_position=true
  - zones.count=17
  cell: 7
  generations: 40
- index: 16
  dir: arm=spawn_drop,zones.count=9/seed-001
  seed: 1
  values:
  - spawn_drop
  - 9
  sets:
  - compat.spawn_height=0.237
  - zones.count=9
  cell: 8
  generations: 40
- index: 17
  dir: arm=spawn_drop,zones.count=9/seed-002
  seed: 2
  values:
  - spawn_drop
  - 9
  sets:
  - compat.spawn_height=0.237
  - zones.count=9
  cell: 8
  generations: 40
- index: 18
  dir: arm=spawn_drop,zones.count=17/seed-001
  seed: 1
  values:
  - spawn_drop
  - 17
  sets:
  - compat.spawn_height=0.237
  - zones.count=17
  cell: 9
  generations: 40
- index: 19
  dir: arm=spawn_drop,zones.count=17/seed-002
  seed: 2
  values:
  - spawn_drop
  - 17
  sets:
  - compat.spawn_height=0.237
  - zones.count=17
  cell: 9
  generations: 40
- index: 20
  dir: arm=reassign,zones.count=9/seed-001
  seed: 1
  values:
  - reassign
  - 9
  sets:
  - compat.reassign_on_relocation=true
  - zones.count=9
  cell: 10
  generations: 40
- index: 21
  dir: arm=reassign,zones.count=9/seed-002
  seed: 2
  values:
  - reassign
  - 9
  sets:
  - compat.reassign_on_relocation=true
  - zones.count=9
  cell: 10
  generations: 40
- index: 22
  dir: arm=reassign,zones.count=17/seed-001
  seed: 1
  values:
  - reassign
  - 17
  sets:
  - compat.reassign_on_relocation=true
  - zones.count=17
  cell: 11
  generations: 40
- index: 23
  dir: arm=reassign,zones.count=17/seed-002
  seed: 2
  values:
  - reassign
  - 17
  sets:
  - compat.reassign_on_relocation=true
  - zones.count=17
  cell: 11
  generations: 40
- index: 24
  dir: arm=box_zones,zones.count=9/seed-001
  seed: 1
  values:
  - box_zones
  - 9
  sets:
  - zones.placement=box
  - zones.count=9
  cell: 12
  generations: 40
- index: 25
  dir: arm=box_zones,zones.count=9/seed-002
  seed: 2
  values:
  - box_zones
  - 9
  sets:
  - zones.placement=box
  - zones.count=9
  cell: 12
  generations: 40
- index: 26
  dir: arm=box_zones,zones.count=17/seed-001
  seed: 1
  values:
  - box_zones
  - 17
  sets:
  - zones.placement=box
  - zones.count=17
  cell: 13
  generations: 40
- index: 27
  dir: arm=box_zones,zones.count=17/seed-002
  seed: 2
  values:
  - box_zones
  - 17
  sets:
  - zones.placement=box
  - zones.count=17
  cell: 13
  generations: 40
- index: 28
  dir: arm=spawn_at_radius,zones.count=9/seed-001
  seed: 1
  values:
  - spawn_at_radius
  - 9
  sets:
  - reproduction.spawn_at_radius=true
  - zones.count=9
  cell: 14
  generations: 40
- index: 29
  dir: arm=spawn_at_radius,zones.count=9/seed-002
  seed: 2
  values:
  - spawn_at_radius
  - 9
  sets:
  - reproduction.spawn_at_radius=true
  - zones.count=9
  cell: 14
  generations: 40
- index: 30
  dir: arm=spawn_at_radius,zones.count=17/seed-001
  seed: 1
  values:
  - spawn_at_radius
  - 17
  sets:
  - reproduction.spawn_at_radius=true
  - zones.count=17
  cell: 15
  generations: 40
- index: 31
  dir: arm=spawn_at_radius,zones.count=17/seed-002
  seed: 2
  values:
  - spawn_at_radius
  - 17
  sets:
  - reproduction.spawn_at_radius=true
  - zones.count=17
  cell: 15
  generations: 40
- index: 32
  dir: arm=qpos_inputs,zones.count=9/seed-001
  seed: 1
  values:
  - qpos_inputs
  - 9
  sets:
  - substrate.joint_input_order=qpos
  - zones.count=9
  cell: 16
  generations: 40
- index: 33
  dir: arm=qpos_inputs,zones.count=9/seed-002
  seed: 2
  values:
  - qpos_inputs
  - 9
  sets:
  - substrate.joint_input_order=qpos
  - zones.count=9
  cell: 16
  generations: 40
- index: 34
  dir: arm=qpos_inputs,zones.count=17/seed-001
  seed: 1
  values:
  - qpos_inputs
  - 17
  sets:
  - substrate.joint_input_order=qpos
  - zones.count=17
  cell: 17
  generations: 40
- index: 35
  dir: arm=qpos_inputs,zones.count=17/seed-002
  seed: 2
  values:
  - qpos_inputs
  - 17
  sets:
  - substrate.joint_input_order=qpos
  - zones.count=17
  cell: 17
  generations: 40
- index: 36
  dir: arm=drop_evaluation,zones.count=9/seed-001
  seed: 1
  values:
  - drop_evaluation
  - 9
  sets:
  - evaluation.fitness=drop_directional
  - evaluation.w_progress=0.5
  - zones.count=9
  cell: 18
  generations: 40
- index: 37
  dir: arm=drop_evaluation,zones.count=9/seed-002
  seed: 2
  values:
  - drop_evaluation
  - 9
  sets:
  - evaluation.fitness=drop_directional
  - evaluation.w_progress=0.5
  - zones.count=9
  cell: 18
  generations: 40
- index: 38
  dir: arm=drop_evaluation,zones.count=17/seed-001
  seed: 1
  values:
  - drop_evaluation
  - 17
  sets:
  - evaluation.fitness=drop_directional
  - evaluation.w_progress=0.5
  - zones.count=17
  cell: 19
  generations: 40
- index: 39
  dir: arm=drop_evaluation,zones.count=17/seed-002
  seed: 2
  values:
  - drop_evaluation
  - 17
  sets:
  - evaluation.fitness=drop_directional
  - evaluation.w_progress=0.5
  - zones.count=17
  cell: 19
  generations: 40
- index: 40
  dir: arm=profile,zones.count=9/seed-001
  seed: 1
  values:
  - profile
  - 9
  sets:
  - compat.profile=authors
  - zones.count=9
  cell: 20
  generations: 40
- index: 41
  dir: arm=profile,zones.count=9/seed-002
  seed: 2
  values:
  - profile
  - 9
  sets:
  - compat.profile=authors
  - zones.count=9
  cell: 20
  generations: 40
- index: 42
  dir: arm=profile,zones.count=17/seed-001
  seed: 1
  values:
  - profile
  - 17
  sets:
  - compat.profile=authors
  - zones.count=17
  cell: 21
  generations: 40
- index: 43
  dir: arm=profile,zones.count=17/seed-002
  seed: 2
  values:
  - profile
  - 17
  sets:
  - compat.profile=authors
  - zones.count=17
  cell: 21
  generations: 40
