# The robots of the next mating window, published by the evolution manager
# (transient local). Slot k of every array is arena slot k: its topics are
# /robot_<k>/..., its controller node controller_<k>.
uint32 generation
uint64 window_seq          # increases with every window of a run
float64 duration_s         # window length, s
uint64[] ids               # individual id in each slot
string[] genomes           # CPPN genome of each slot, JSON (neat crate format)
float64[] x                # start position, m
float64[] y
float64[] yaw              # start yaw, rad
int32[] zone               # assigned zone index, -1 for none
float64[] zones_x          # zone centres during the window, m
float64[] zones_y
