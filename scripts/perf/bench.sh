#!/usr/bin/env bash
# The solver benchmark of issue 6, on this machine: for 1 and 2 threads, the setup (neighbour search,
# reference pairs, shape matrices) and the step rate on the paper's 90 x 90 x 10 lattice (elastic, 101
# steps), then one full paper-target run (concrete, contact, 300 us), then how the step cost grows with
# the particle count (10 k to 650 k, 20 steps each) with the peak resident memory per particle.
# Record the output in docs/PERFORMANCE.md with the date and the machine.
# Usage: scripts/perf/bench.sh [--quick | --scaling-only]   (--quick: skip the full run and the 650 k
# lattice; --scaling-only: only the scaling)
set -euo pipefail
cd "$(dirname "$0")/../.."
quick=${1:-}
# HETEROSPH_BIN=PATH runs that binary instead of building the release one.
bin=${HETEROSPH_BIN:-target/release/heterosph}
[ -n "${HETEROSPH_BIN:-}" ] || cargo build --release --locked --quiet
work=$(mktemp -d -t heterosph-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
# The step rate, then the ms/step of each part of the step.
rate() { grep -o -e 'setup [0-9.]* s; [0-9]* steps.*threads)' -e 'ms/step in .*' ; }

if [ "$quick" != "--scaling-only" ]; then
echo "== step rate, paper lattice (81 000 particles, elastic)"
for threads in 1 2; do
  echo -n "threads $threads: "
  "$bin" simulate campaigns/scenes/paper-lattice-elastic.toml --threads "$threads" --out "$work/step-$threads" 2>&1 | rate
done
echo "reference: a naive loop does ~0.4e6 particle-steps/s per core here (213 ms/step, measured before the solver was written)"

if [ "$quick" != "--quick" ]; then
  echo "== one paper-target run (concrete, contact, 300 us)"
  for threads in 1 2; do
    echo -n "threads $threads: "
    "$bin" simulate campaigns/scenes/paper-target.toml --threads "$threads" --out "$work/target-$threads" 2>&1 | rate
  done
fi
fi

echo "== scaling: 20 steps on the paper's 450 x 450 x 50 mm plate, 1 thread"
echo "spacing_mm particles ms_per_step particle_steps_per_s peak_rss_mib bytes_per_particle"
spacings="0.01 0.005 0.003125 0.0025"
[ "$quick" = "--quick" ] && spacings="0.01 0.005 0.003125"
for dx in $spacings; do
  scene="$work/scale-$dx.toml"
  # 20 steps of dt = 0.1 * 2.4 dx / c_p (c_p = 3770 m/s).
  end=$(python3 -c "print(20 * 0.1 * 2.4 * $dx / 3770.0)")
  sed -e "s/^spacing_m = .*/spacing_m = $dx/" -e "s/^end_time_s = .*/end_time_s = $end/" \
    -e "s/^output_interval_s = .*/output_interval_s = $end/" campaigns/scenes/paper-lattice-elastic.toml >"$scene"
  /usr/bin/time -f "%M" -o "$work/rss" "$bin" simulate "$scene" --threads 1 --out "$work/scale-out" 2>"$work/log" || {
    cat "$work/log" >&2
    exit 1
  }
  python3 - "$dx" "$work/log" "$work/rss" <<'PY'
import re, sys
dx, log, rss = sys.argv[1], open(sys.argv[2]).read(), int(open(sys.argv[3]).read().split()[-1])
n = int(re.search(r"(\d+) particles", log).group(1))
ms = float(re.search(r"\(([0-9.]+) ms/step", log).group(1))
rate = float(re.search(r"([0-9.e+]+) particle-steps/s", log).group(1))
print(f"{1e3 * float(dx):g} {n} {ms:.1f} {rate:.3e} {rss / 1024:.0f} {rss * 1024 / n:.0f}")
PY
done
