#!/usr/bin/env bash
# Set up, build and run the main job: a short demo of 30 ARIEL geckos with
# seeded open-loop gaits in the shared periodic 25 m x 25 m arena.
#   usage: bash launch_scripts/run.sh [spatial-ee demo options, e.g. --robots 10 --seconds 5 --seed 2]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
SETUP_SKIP_PYTHON=1 bash launch_scripts/setup.sh
cargo build --release --quiet --bin spatial-ee
exec ./target/release/spatial-ee demo "$@"
