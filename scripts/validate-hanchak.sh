#!/usr/bin/env bash
# Validation against Hanchak et al. (1992), issue 9. By default runs the homogeneous sweep
# campaigns/hanchak1992-sweep.toml (7 striking velocities, the model of record), the finer convergence check
# campaigns/hanchak1992-fine.toml and the 4-seed scatter at 434 m/s campaigns/hanchak1992-scatter.toml,
# then writes the comparison into docs/VALIDATION.md (between its markers) and
# docs/images/validation-hanchak1992.png. --full runs campaigns/hanchak1992.toml instead of the
# homogeneous sweep (the random field x 8 seeds at every velocity too, 63 simulations) and compares
# that. Interrupted, it resumes where it stopped. Cost on 2 cores (2026-12-15, with particle contact):
# ~1 h for the homogeneous sweep (with debris friction, 2026-12-16), ~40 min for the fine check, ~20 min for the scatter, ~5 h more for
# --full. --compare-only writes the comparison from what is committed, running nothing.
# Usage: scripts/validate-hanchak.sh [--full] [--compare-only] [--threads N]
set -euo pipefail
cd "$(dirname "$0")/.."
compare_only=false
main=hanchak1992-sweep
threads=$(nproc)
while [ $# -gt 0 ]; do
  case "$1" in
    --full) main=hanchak1992; shift ;;
    --compare-only) compare_only=true; shift ;;
    --threads) threads=$2; shift 2 ;;
    *) echo "usage: $0 [--full] [--compare-only] [--threads N]" >&2; exit 2 ;;
  esac
done
# HETEROSPH_BIN=PATH runs that binary instead of building the release one.
bin=${HETEROSPH_BIN:-target/release/heterosph}
[ -n "${HETEROSPH_BIN:-}" ] || cargo build --release --locked --quiet
if ! $compare_only; then
  # submit skips what is committed, so a rerun continues an interrupted campaign.
  for campaign in "$main" hanchak1992-fine hanchak1992-scatter; do
    $bin submit "campaigns/$campaign.toml" --threads "$threads" || true
  done
fi
$bin validate "results/$main" --convergence results/hanchak1992-fine \
  --experiment campaigns/validation/hanchak1992_48mpa.csv \
  --out docs/VALIDATION.md --picture docs/images/validation-hanchak1992.png \
  --picture-link images/validation-hanchak1992.png
