# provenance: what made this run (written by spatial-ee; each resume adds a session)
# sessions:
# - action: start
#   program: spatial-ee
#   version: 0.1.0
#   commit: e213d4a2e37018d072aa5df0be821c50d53d0c63
#   dirty: false
#   host: vm
#   command:
#   - /work/old-target/release/spatial-ee
#   - run
#   - configs/density_death.yaml
#   - --out
#   - /tmp/gold_old/density_death
#   - --set
#   - generations=3
#   - --set
#   - population.initial=10
#   - --set
#   - window.duration_s=3
#   - --set
#   - evaluation.duration_s=2
#   - --set
#   - threads=1
#   - --set
#   - zones.radius=6
#   started: 2026-12-25T04:54:42Z
#   ended: 2026-12-25T04:54:45Z
#   mujoco: 3.17.0
#   threads: 1
#   driver: in-process
#   lockstep: null
name: density_death
seed: 1
generations: 3
threads: 1
world:
  width: 25.0
  height: 25.0
population:
  initial: 10
  min: 1
  max: 100
evaluation:
  duration_s: 2.0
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
  duration_s: 3.0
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
  radius: 6.0
  min_distance: 4.0
  relocation: event
  interval: 10
reproduction:
  offspring_per_pair: 2
  spawn_radius: 3.0
energy:
  enabled: false
  initial: 100.0
  depletion: 5.0
  mating_cost: 25.0
death:
  method: density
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
