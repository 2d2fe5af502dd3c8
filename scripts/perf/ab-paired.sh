#!/usr/bin/env bash
# A/B timing on a noisy two-core machine: both binaries run the scene at once, one thread each,
# pinned one per core, and swap cores every round, so that the core and the minute each saw are
# shared. Prints each run's step rate and its phase times. Compare phases of the same round only.
# Usage: scripts/perf/ab-paired.sh OLD_BIN NEW_BIN SCENE.toml [ROUNDS]   (default 2 rounds)
set -euo pipefail
old=$1 new=$2 scene=$3 rounds=${4:-2}
work=$(mktemp -d -t heterosph-ab.XXXXXX)
trap 'rm -rf "$work"' EXIT
for round in $(seq "$rounds"); do
  cores=(0 1)
  [ $((round % 2)) = 0 ] && cores=(1 0)
  taskset -c "${cores[0]}" "$old" simulate "$scene" --threads 1 --out "$work/old" >"$work/old.log" 2>&1 &
  taskset -c "${cores[1]}" "$new" simulate "$scene" --threads 1 --out "$work/new" >"$work/new.log" 2>&1 &
  wait
  for side in old new; do
    [ "$side" = old ] && core=${cores[0]} || core=${cores[1]}
    echo "round $round $side (core $core): $(grep -o -e '([0-9.]* ms/step' -e 'ms/step in .*' "$work/$side.log" | tr '\n' ' ')"
  done
done
