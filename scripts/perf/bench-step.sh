#!/usr/bin/env bash
# Times the solver's step on the paper's 90 x 90 x 10 lattice (81 000 particles, kappa 1.2) on 1 and 2
# threads. Prints setup time, ms per step and particle-steps/s; record them in docs/PERFORMANCE.md.
# Usage: scripts/perf/bench-step.sh [PROFILE]   (PROFILE: release (default) or perf)
set -euo pipefail
cd "$(dirname "$0")/../.."
profile=${1:-release}
cargo build --profile "$profile" --locked --quiet
bin=target/$profile/heterosph
for threads in 1 2; do
  "$bin" simulate campaigns/scenes/paper-lattice-elastic.toml --threads "$threads" --out "results/bench-step-$threads" 2>&1 |
    grep 'steps to'
done
echo "reference: a naive loop does ~0.4e6 particle-steps/s per core here (213 ms/step, measured before the solver was written)"
