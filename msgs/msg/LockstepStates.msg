# One lockstep control step of every slot at once, published by the physics
# node for the controller processes: the same numbers as the step's
# /robot_<k>/direction and /robot_<k>/joint_states, in one message instead
# of two per slot. Slot k's values are entry k of each array.
builtin_interfaces/Time stamp  # simulation time of the step (step x 2 ms)
uint32 joints                  # positions per slot (8)
float64[] position             # slot after slot, `joints` each, actuator order, rad
float64[] direction_x          # per slot: the direction input of the controller
float64[] direction_y
