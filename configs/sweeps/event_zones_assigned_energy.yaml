# Event-driven zones + assigned-zone bias + energy death (docs/method.md section 9):
# zone count x mating cost {10, 25, 50}, 48 seeds each: 5 x 3 x 48 = 720
# runs of up to 100 generations. The zone counts span the phase
# transition's range 9..17 in steps of 2.
name: event_zones_assigned_energy
base: ../event_zones_assigned_energy.yaml
axes:
  zones.count: [9, 11, 13, 15, 17]
  energy.mating_cost: [10, 25, 50]
seeds: 48
