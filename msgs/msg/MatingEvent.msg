uint32 generation
uint64 a
uint64 b
float64 distance             # periodic distance between the mates, m
int32 zone                   # zone index, -1 outside zone pairing
