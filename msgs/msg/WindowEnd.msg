# Where each slot's robot ended the window, published by the physics node.
uint64 window_seq
uint32 generation
float64[] x
float64[] y
float64[] yaw
uint32[] trajectory_lengths  # points per slot; the points follow slot by slot
float64[] trajectory_x
float64[] trajectory_y
uint64 timeouts              # control steps a slot's command came too late
uint64 dropped               # malformed or unknown commands dropped
uint32 arena_resets          # times the physics went unstable (each undone, poses kept)
string error                 # empty when the window ran
