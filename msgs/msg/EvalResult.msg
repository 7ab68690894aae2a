# Fitness of each genome of an EvalRequest, in order.
uint64 request_id
float64[] fitness
string error                 # empty on success
