#!/usr/bin/env bash
# Set up everything and run the whole test suite, the tests inside a
# loopback-only network namespace.
#   usage: bash launch_scripts/test.sh [extra cargo test args...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# SETUP_SLURM=1: the one-node SLURM cluster of the sweep test (Debian's
# packages, seconds); the test then requires it instead of skipping.
SETUP_SLURM=1 bash launch_scripts/setup.sh
export SPATIAL_EE_REQUIRE_SLURM=1
# Fetch and build with the network (crates.io); then run with none. The
# ecosystem tests start the release binaries of the nodes.
cargo build --release --workspace --bins --quiet
cargo test --workspace --no-run --quiet
export SPATIAL_EE_BIN_DIR="$root/target/release"
bash launch_scripts/loopback.sh cargo test --workspace --offline "$@"
