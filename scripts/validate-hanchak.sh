#!/usr/bin/env bash
# Validation against Hanchak et al. (1992), issue 9: runs campaigns/hanchak1992.toml (7 striking
# velocities, homogeneous + a random field x 8 seeds; 63 simulations) and the finer convergence
# check campaigns/hanchak1992-fine.toml, then writes the comparison into docs/VALIDATION.md (between
# its markers) and docs/images/validation-hanchak1992.png. Interrupted, it resumes where it stopped.
# Cost on 2 cores (2026-12-12): ~50 min for the homogeneous sweep and the fine check, ~5 h for the
# 56 heterogeneous runs. --compare-only writes the comparison from what is committed, running nothing.
# Usage: scripts/validate-hanchak.sh [--compare-only] [--threads N]
set -euo pipefail
cd "$(dirname "$0")/.."
compare_only=false
threads=$(nproc)
while [ $# -gt 0 ]; do
  case "$1" in
    --compare-only) compare_only=true; shift ;;
    --threads) threads=$2; shift 2 ;;
    *) echo "usage: $0 [--compare-only] [--threads N]" >&2; exit 2 ;;
  esac
done
cargo build --release --locked --quiet
bin=target/release/heterosph
if ! $compare_only; then
  # submit skips what is committed, so a rerun continues an interrupted campaign.
  $bin submit campaigns/hanchak1992-fine.toml --threads "$threads" || true
  $bin submit campaigns/hanchak1992.toml --threads "$threads" || true
fi
$bin validate results/hanchak1992 --convergence results/hanchak1992-fine \
  --experiment campaigns/validation/hanchak1992_48mpa.csv \
  --out docs/VALIDATION.md --picture docs/images/validation-hanchak1992.png \
  --picture-link images/validation-hanchak1992.png
