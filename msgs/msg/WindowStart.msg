# The manager lets the physics node start the window of `window_seq` once
# every slot has a ready controller.
uint64 window_seq
