#!/usr/bin/env bash
# The per-step cost of a quarter model against the full slab it stands for, side by side: the
# Hanchak slab (campaigns/scenes/hanchak1992-48mpa.toml) and its quarter
# (hanchak1992-48mpa-quarter.toml) at 434 m/s to END_S, both without reference updates, run at
# once on one thread each, pinned one per core, swapping cores every round (ab-paired.sh, with the
# full scene as the old side and the quarter as the new). Prints each run's time per step and its
# phase times.
# Usage: scripts/perf/quarter-vs-full.sh BIN THICKNESS_PARTICLES WIDTH_PARTICLES END_S [ROUNDS]
#   e.g. scripts/perf/quarter-vs-full.sh target/release/heterosph 14 48 300e-6 2   (12.7 mm)
#        scripts/perf/quarter-vs-full.sh target/release/heterosph 20 68 150e-6 2   (8.9 mm)
set -euo pipefail
bin=$1 nz=$2 nx=$3 end=$4 rounds=${5:-2}
work=$(mktemp -d -t heterosph-quarter.XXXXXX)
trap 'rm -rf "$work"' EXIT
dx=$(python3 -c "print(repr(0.178 / $nz))")
full=$(python3 -c "print(repr($nx * 0.178 / $nz))")
half=$(python3 -c "print(repr($nx / 2 * 0.178 / $nz))")
common="s/spacing_m = 0.0089/spacing_m = $dx/; s/speed_m_s = 606.0/speed_m_s = 434.0/; s/end_time_s = 3e-3/end_time_s = $end/"
sed -e "$common" -e "s/size_m = \[0.6052, 0.6052, 0.178\]/size_m = [$full, $full, 0.178]/" \
  -e "s/stop = \"residual_velocity\"/stop = \"damage_settled\"\nreference_update = 0.0/" \
  campaigns/scenes/hanchak1992-48mpa.toml > "$work/full.toml"
sed -e "$common" -e "s/size_m = \[0.3026, 0.3026, 0.178\]/size_m = [$half, $half, 0.178]/" \
  -e "s/stop = \"residual_velocity\"/stop = \"damage_settled\"/" \
  campaigns/scenes/hanchak1992-48mpa-quarter.toml > "$work/quarter.toml"
"$(dirname "$0")/ab-paired.sh" "$bin" "$bin" "$work/full.toml" "$rounds" "$work/quarter.toml"
