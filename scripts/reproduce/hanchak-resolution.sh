#!/usr/bin/env bash
# The Hanchak resolution study on quarter models (campaigns/validation/hanchak1992-quarter-resolution.toml;
# docs/VALIDATION.md, "Resolution on quarter models"): each of its 8 jobs as its own one-thread shard,
# two at a time, under /usr/bin/time for its peak resident memory, then the table, the Richardson
# estimates and the plot (`heterosph resolution`). About 35 min on 2 cores; a rerun runs only the
# jobs without a result.
#
#   scripts/reproduce/hanchak-resolution.sh [RESULTS_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
campaign=campaigns/validation/hanchak1992-quarter-resolution.toml
out=${1:-results/hanchak1992-quarter-resolution}
jobs=8
cargo build --release --locked
mkdir -p "$out"
# One shard a job, so that each job's peak memory is its own process's.
seq 0 $((jobs - 1)) | xargs -P 2 -I{} sh -c \
  "/usr/bin/time -f '{} %M' -a -o '$out/peak-rss-kib.txt' target/release/heterosph submit '$campaign' --out '$out' --threads 1 --shard {}/$jobs > '$out/shard-{}.log' 2>&1"
target/release/heterosph resolution "$out" --out docs/VALIDATION.md --picture docs/images/hanchak-resolution.png
