//! spatial-ee: the command-line entry point.
fn main() {}
