# A genotype born in the run (every one is published once, transient local).
uint64 id
uint64[] parents             # empty for the initial population
uint32 birth_generation
float64 fitness
string genome                # JSON (neat crate format)
