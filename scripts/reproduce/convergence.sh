#!/usr/bin/env bash
# Speed against error on the paper target: runs campaigns/validation/convergence-paper.toml (four
# spacings from 10 to 3.57 mm, four time-step factors, both kernels) as two one-thread shards at
# once, so that each run's wall time is one core's cost, then writes the table, the Richardson
# estimate and the picture into docs/SPEED_VS_ERROR.md. Resumable: rerun it after an interruption
# and only the missing runs run. About 17 min on 2 cores (2026-12-23), 11 of them the 3.57 mm run.
# Usage: scripts/reproduce/convergence.sh [--report-only]
set -euo pipefail
cd "$(dirname "$0")/../.."
# HETEROSPH_BIN=PATH runs that binary instead of building the release one.
bin=${HETEROSPH_BIN:-target/release/heterosph}
[ -n "${HETEROSPH_BIN:-}" ] || cargo build --release --locked --quiet
campaign=campaigns/validation/convergence-paper.toml
dir=results/convergence-paper
if [ "${1:-}" != "--report-only" ]; then
  "$bin" submit "$campaign" --threads 1 --shard 0/2 &
  first=$!
  "$bin" submit "$campaign" --threads 1 --shard 1/2
  wait "$first"
fi
"$bin" status "$dir"
"$bin" convergence "$dir" --out docs/SPEED_VS_ERROR.md --picture docs/images/speed-vs-error.png
