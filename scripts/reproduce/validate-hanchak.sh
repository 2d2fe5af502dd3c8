#!/usr/bin/env bash
# Validation against Hanchak et al. (1992), issue 9. Runs the homogeneous sweep
# campaigns/validation/hanchak1992-sweep.toml (7 striking velocities at 8.9 mm, the model of record), the finer
# convergence check campaigns/validation/hanchak1992-fine.toml (7.12 mm) and the 4-seed scatter at 434 m/s
# campaigns/validation/hanchak1992-scatter.toml, then writes the comparison into docs/VALIDATION.md (between its
# markers) and docs/images/validation-hanchak1992.png. --full also runs the ensemble
# campaigns/validation/hanchak1992.toml (12.7 mm; homogeneous and a random field x 8 seeds at every velocity, 63
# simulations) and writes its comparison, with the 8.9 mm sweep as the finer run, into
# docs/VALIDATION_ENSEMBLE.md. Interrupted, it resumes where it stopped. Cost on 2 cores (2026-12-16):
# ~20 min for the sweep, ~25 min for the fine check, ~15 min for the scatter, ~50 min more for --full.
# --compare-only writes the comparisons from what is committed, running nothing.
# Usage: scripts/reproduce/validate-hanchak.sh [--full] [--compare-only] [--threads N]
set -euo pipefail
cd "$(dirname "$0")/../.."
compare_only=false
full=false
threads=$(nproc)
while [ $# -gt 0 ]; do
  case "$1" in
    --full) full=true; shift ;;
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
  campaigns="hanchak1992-sweep hanchak1992-fine hanchak1992-scatter"
  $full && campaigns="$campaigns hanchak1992"
  for campaign in $campaigns; do
    $bin submit "campaigns/validation/$campaign.toml" --threads "$threads" || true
  done
fi
$bin validate results/hanchak1992-sweep --convergence results/hanchak1992-fine \
  --experiment campaigns/validation/hanchak1992_48mpa.csv \
  --out docs/VALIDATION.md --picture docs/images/validation-hanchak1992.png \
  --picture-link images/validation-hanchak1992.png
if $full; then
  $bin validate results/hanchak1992 --convergence results/hanchak1992-sweep \
    --experiment campaigns/validation/hanchak1992_48mpa.csv \
    --out docs/VALIDATION_ENSEMBLE.md --picture docs/images/validation-hanchak1992-ensemble.png \
    --picture-link images/validation-hanchak1992-ensemble.png
fi
