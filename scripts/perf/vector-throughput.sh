#!/usr/bin/env bash
# One core's clock and vector floating-point rate (docs/PERFORMANCE.md, "Known
# bounds"): builds scripts/perf/prototype/vector_throughput.rs and runs it pinned to core 0.
set -euo pipefail
cd "$(dirname "$0")/../.."
work=$(mktemp -d -t heterosph-vt.XXXXXX)
trap 'rm -rf "$work"' EXIT
rustc -C opt-level=3 --edition 2021 -o "$work/vt" scripts/perf/prototype/vector_throughput.rs
taskset -c "${CORE:-0}" "$work/vt"
