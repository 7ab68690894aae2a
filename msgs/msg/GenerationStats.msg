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
