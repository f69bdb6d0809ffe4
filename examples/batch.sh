#!/usr/bin/env bash
# Batch identification over several data files, the way CI and lab scripts use sixdof-id.
#
#   examples/batch.sh [OUTDIR]
#
# For every data file: identify with all samples pooled, write JSON and Markdown reports, and
# compare the single-sample paper experiment against the stored reference (exit 1 on drift).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${SIXDOF_ID:-.venv/bin/sixdof-id}
OUT=${1:-out/batch}
mkdir -p "$OUT"
CONFIG=configs/paper_robot.yaml

# 1. a second data set: the same robot under a multi-sine motion of all six hinges
"$BIN" simulate "$CONFIG" --motion multisine --seed 7 --duration 1 --rate 500 \
    --output "$OUT/multisine.csv"

status=0
for data in data/paper_motion.csv "$OUT/multisine.csv"; do
    name=$(basename "$data" .csv)
    "$BIN" solve "$CONFIG" "$data" --times all --format json --output "$OUT/$name.json"
    "$BIN" solve "$CONFIG" "$data" --times all --format markdown --output "$OUT/$name.md"
    echo "identified $data -> $OUT/$name.json"
done

# 2. regression check against the stored reference of the paper experiment
"$BIN" solve "$CONFIG" data/paper_motion.csv --time 1.2 --method paper --format csv \
    --output "$OUT/paper_t1.2.csv" \
    --expect data/paper_expected.json --rtol 1e-6 --atol 1e-9 || status=$?
exit "$status"
