# A controller process's answers to one LockstepStates: the same numbers as
# /robot_<k>/joint_commands of its slots, in one message.
builtin_interfaces/Time stamp  # the stamp of the LockstepStates answered
uint32 process                 # controller process index
uint32[] slots                 # the slots answered, ascending
float64[] data                 # slot after slot, 8 joint targets each, rad
