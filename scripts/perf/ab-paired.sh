#!/usr/bin/env bash
# A/B timing on a noisy two-core machine: both binaries run the scene at once, one thread each,
# pinned one per core, and swap cores every round, so that the core and the minute each saw are
# shared. Prints each run's steps, step rate and phase times. Compare phases of the same round only.
# With NEW_SCENE the new binary runs that scene instead (one binary on two scenes, as
# quarter-vs-full.sh), and each side is named by its scene's file name.
# Usage: scripts/perf/ab-paired.sh OLD_BIN NEW_BIN SCENE.toml [ROUNDS] [NEW_SCENE.toml]   (default 2 rounds)
set -euo pipefail
old=$1 new=$2 scene=$3 rounds=${4:-2} new_scene=${5:-$3}
names=(old new)
[ $# -ge 5 ] && names=("$(basename "$scene" .toml)" "$(basename "$new_scene" .toml)")
work=$(mktemp -d -t heterosph-ab.XXXXXX)
trap 'rm -rf "$work"' EXIT
for round in $(seq "$rounds"); do
  cores=(0 1)
  [ $((round % 2)) = 0 ] && cores=(1 0)
  taskset -c "${cores[0]}" "$old" simulate "$scene" --threads 1 --out "$work/a" >"$work/a.log" 2>&1 &
  taskset -c "${cores[1]}" "$new" simulate "$new_scene" --threads 1 --out "$work/b" >"$work/b.log" 2>&1 &
  wait
  for k in 0 1; do
    side=$([ "$k" = 0 ] && echo a || echo b)
    echo "round $round ${names[$k]} (core ${cores[$k]}): $(grep -o -e '[0-9]* steps to' -e '([0-9.]* ms/step' -e 'ms/step in .*' "$work/$side.log" | tr '\n' ' ')"
  done
done
