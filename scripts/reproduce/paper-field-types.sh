#!/usr/bin/env bash
# One run of the paper target per field type (same seed; the transition layer with coarse sharp grains), plus the two hard cases of issue 4 (10 %
# pores of mass factor 1e-3; amplitude 0.9). Scenes are derived from campaigns/scenes/paper-target.toml
# into results/field-types/, each run writes its result.json and damage.png beside its scene, and the
# mass-factor maps go to results/field-types/fields/. About 3 min per run on 2 cores.
# Usage: scripts/reproduce/paper-field-types.sh [SEED [NAME]]   (NAME: run only that one)
set -euo pipefail
cd "$(dirname "$0")/../.."
seed=${1:-1}
out=results/field-types
mkdir -p "$out"
# HETEROSPH_BIN=PATH runs that binary instead of building the release one.
bin=${HETEROSPH_BIN:-target/release/heterosph}
[ -n "${HETEROSPH_BIN:-}" ] || cargo build --release --locked --quiet
base=campaigns/scenes/paper-target.toml

scene() { # name, heterogeneity body
  local file="$out/$1.toml"
  sed "s/^name = \"paper-target\"/name = \"$1\"/" "$base" >"$file"
  if [ -n "$2" ]; then printf '\n[heterogeneity]\n%b\nseed = %s\n' "$2" "$seed" >>"$file"; fi
  echo "$file"
}

runs=(
  "homogeneous|"
  "random|field = \"random\"\ndistribution = \"uniform\"\namplitude = 0.2"
  "depth-projection|field = \"depth_projection\"\ndistribution = \"uniform\"\namplitude = 0.2"
  "laminar-projection|field = \"laminar_projection\"\ndistribution = \"uniform\"\namplitude = 0.2"
  "transition-layer|field = \"transition_layer\"\ndistribution = \"uniform\"\namplitude = 0.2\ngrading = \"coarse\"\ngrain_shape = \"sharp\""
  "pores-10pc|field = \"random\"\ndistribution = \"pores\"\npore_fraction = 0.1\npore_factor = 1e-3"
  "amplitude-0.9|field = \"random\"\ndistribution = \"uniform\"\namplitude = 0.9"
)
only=${2:-}
for entry in "${runs[@]}"; do
  name=${entry%%|*}
  body=${entry#*|}
  if [ -n "$only" ] && [ "$only" != "$name" ]; then continue; fi
  file=$(scene "$name" "$body")
  if [ -n "$body" ]; then "$bin" fields "$file" --out "$out/fields" 2>&1 | tail -1; fi
  "$bin" simulate "$file" --out "$out/$name" 2>&1 | tail -2 || true
done
