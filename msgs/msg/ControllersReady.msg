# A controller process has decoded the genomes of its slots for a window.
uint64 window_seq
uint32 process             # controller process index
uint32[] slots             # slots it will answer for
