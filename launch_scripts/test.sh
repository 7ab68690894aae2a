#!/usr/bin/env bash
# Set up everything and run the whole test suite, the tests inside a
# loopback-only network namespace.
#   usage: bash launch_scripts/test.sh [extra cargo test args...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash launch_scripts/setup.sh
# Fetch and build with the network (crates.io); then run with none.
cargo test --workspace --no-run --quiet
bash launch_scripts/loopback.sh cargo test --workspace --offline "$@"
