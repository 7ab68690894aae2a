# Isolated fitness evaluations asked of the physics node.
uint64 request_id
uint8 PURPOSE_BIRTH=0        # the configured fitness
uint8 PURPOSE_INCUBATION=1   # directional fitness
uint8 purpose
string[] genomes             # JSON (neat crate format)
