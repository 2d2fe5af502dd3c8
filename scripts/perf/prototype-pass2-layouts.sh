#!/usr/bin/env bash
# The layout prototype behind the tiles of docs/PERFORMANCE.md (its 2026-12-17 entry, in git): builds
# scripts/perf/prototype/pass2_layouts.rs for the x86-64 baseline (SSE2) and for x86-64-v3 (AVX2) and runs
# both, with C's tiles at span 1,810 and at span 470 (XMID=1), pinned to core 0.
set -euo pipefail
cd "$(dirname "$0")/../.."
work=$(mktemp -d -t heterosph-proto.XXXXXX)
trap 'rm -rf "$work"' EXIT
rustc -C opt-level=3 --edition 2021 -o "$work/sse2" scripts/perf/prototype/pass2_layouts.rs
rustc -C opt-level=3 -C target-cpu=x86-64-v3 --edition 2021 -o "$work/avx2" scripts/perf/prototype/pass2_layouts.rs
for build in sse2 avx2; do
  for xmid in "" 1; do
    echo "== $build${xmid:+, XMID=1}"
    XMID=$xmid taskset -c 0 "$work/$build" | grep -E '^(A|B|C) '
  done
done
