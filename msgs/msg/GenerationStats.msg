# One row of generations.csv, published when a generation finishes.
uint32 generation
uint64 population
uint64 births
uint64 deaths
uint64 matings
float64 mean_pair_distance
float64 fitness_min
float64 fitness_mean
float64 fitness_max
float64 fitness_std
float64 energy_mean
float64 dispersion
float64 zone_occupancy
uint32 diverged              # newborns' isolated evaluations that diverged (fitness 0)
uint32 arena_resets          # unstable arena steps in the window (undone)
string outcome               # "", "completed", "extinct" or "exploded"
# What the run's nodes dropped during this generation (all zero in-process;
# generations.csv leaves these out, so a disturbed run's records equal an
# undisturbed one's):
uint64 command_timeouts      # control steps a slot's command came too late (physics)
uint64 commands_dropped      # malformed, unknown or foreign commands (physics)
string[] dropped_topics      # topics the manager dropped samples on
uint64[] dropped_malformed   # per topic: samples that failed their checks
uint64[] dropped_foreign     # per topic: samples of a participant not the run's
