#!/usr/bin/env bash
# Copy the small records of every finished run of a sweep folder (its
# sweep.yaml, and per run config.yaml, generations.csv, summary.json) into
# a folder that `spatial-ee analyze` reads like the sweep itself, so that a
# sweep's results outlive the machine that ran it.
#   usage: bash docs/reproduction/collect_runs.sh SWEEP_DIR OUT_DIR
set -euo pipefail
src="$1"
out="$2"
mkdir -p "$out"
cp "$src/sweep.yaml" "$out/"
[ -f "$src/base.yaml" ] && cp "$src/base.yaml" "$out/"
n=0
while IFS= read -r summary; do
  run="$(dirname "$summary")"
  rel="${run#"$src"/}"
  mkdir -p "$out/$rel"
  cp "$run/config.yaml" "$run/generations.csv" "$run/summary.json" "$out/$rel/"
  n=$((n + 1))
done < <(find "$src" -name summary.json -not -path "*/report/*" | sort)
echo "collect_runs: $n finished runs of $src in $out" >&2
