#!/usr/bin/env bash
# Set up, build and run the main job: the quickstart experiment (16 geckos,
# 30 generations of spatially embedded evolution, about two minutes), with
# records in runs/quickstart-seed<seed>/ (a new folder per run).
#   usage: bash launch_scripts/run.sh [spatial-ee run options, e.g. --seed 2 --out DIR --pictures]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
SETUP_SKIP_PYTHON=1 bash launch_scripts/setup.sh
cargo build --release --quiet --bin spatial-ee
out=()
case " $* " in
  *" --out "* | *" --out="*) ;;
  *) out=(--out "runs/quickstart-$(date +%Y%m%d-%H%M%S)") ;;
esac
exec ./target/release/spatial-ee run configs/quickstart.yaml "${out[@]}" "$@"
