# provenance: what made this run (written by spatial-ee; each resume adds a session)
# sessions:
# - action: start
#   program: spatial-ee
#   version: 0.1.0
#   commit: 601f0496a0c78e94a798060461b032060b87e299
#   dirty: false
#   host: vm
#   command:
#   - /work/science-target/release/spatial-ee
#   - run
#   - /work/science/sweeps/authors/ablation/base.yaml
#   - --seed
#   - '1'
#   - --set
#   - compat.window_yaw_zero=true
#   - --set
#   - zones.count=17
#   - --out
#   - /work/science/sweeps/authors/ablation/arm=yaw_zero,zones.count=17/seed-001
#   - --threads
#   - '1'
#   started: 2026-12-25T06:46:06Z
#   ended: 2026-12-25T06:55:48Z
#   mujoco: 3.17.0
#   threads: 1
#   driver: in-process
#   lockstep: null
name: event_zones_assigned_energy
seed: 1
generations: 40
threads: 1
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
  count: 17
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
compat:
  window_yaw_zero: true
