#!/usr/bin/env bash
# What each physics module and output costs when on, and that it costs nothing when off (issue 6,
# "model only what a scene needs"): the paper target (campaigns/scenes/paper-target.toml, 81,000
# particles) for its first 60 us (about 210 steps: entry, crushing and the first loose particles),
# once as it is and once with one switch flipped, on one thread, every variant REPEAT times
# interleaved (this machine drifts by 20-30 % within minutes, so only neighbours in time compare).
# Prints one row per variant: the median ms/step and the change against the base rows.
# Usage: scripts/perf/module-costs.sh [REPEAT]   (default 2; HETEROSPH_BIN=PATH runs that binary,
# MODULE_COSTS_END_S=T simulates T seconds instead of 60e-6)
set -euo pipefail
cd "$(dirname "$0")/../.."
repeat=${1:-2}
bin=${HETEROSPH_BIN:-target/release/heterosph}
[ -n "${HETEROSPH_BIN:-}" ] || cargo build --release --locked --quiet
work=$(mktemp -d -t heterosph-modules.XXXXXX)
trap 'rm -rf "$work"' EXIT

end=${MODULE_COSTS_END_S:-60e-6}
# Each variant is the paper target with its text edited.
python3 - "$work" "$end" <<'PY'
import pathlib, re, sys

work, end = pathlib.Path(sys.argv[1]), sys.argv[2]
base = pathlib.Path("campaigns/scenes/paper-target.toml").read_text()
base = re.sub(r"(?m)^end_time_s = .*$", f"end_time_s = {end}", base)
concrete = "[material.concrete]\n"
variants = {
    "base": base,
    # Damage, crack band, HJC EOS and strength all go with the concrete section: elastic concrete.
    "elastic": re.sub(r"\[material\.concrete\]\n(?:[^\[\n][^\n]*\n)*", "", base),
    "no-rate-effects": base.replace(concrete, concrete + "rate_effects = false\n"),
    "no-particle-contact": base + "\n[contact]\nparticles = false\n",
    "debris-friction": base + "\n[contact]\nparticle_friction = 0.4\n",
    "random-field": base
    + '\n[heterogeneity]\nfield = "random"\ndistribution = "uniform"\namplitude = 0.2\nseed = 1\n',
    "history-every-step": re.sub(r"(?m)^output_interval_s = .*$", "output_interval_s = 1e-9", base),
    "no-history": re.sub(r"(?m)^output_interval_s = .*$", f"output_interval_s = {end}", base),
}
for name, text in variants.items():
    (work / f"{name}.toml").write_text(text)
PY

names=(base elastic no-rate-effects no-particle-contact debris-friction random-field history-every-step no-history vtk-every-10)
for r in $(seq "$repeat"); do
  for name in "${names[@]}"; do
    scene=$work/$name.toml
    extra=()
    if [ "$name" = vtk-every-10 ]; then scene=$work/base.toml; extra=(--vtk-every 10); fi
    "$bin" simulate "$scene" --threads 1 --out "$work/out-$name" "${extra[@]}" >"$work/log" 2>&1 || {
      echo "$name: simulate failed" >&2
      cat "$work/log" >&2
      exit 1
    }
    grep -o '[0-9.]* ms/step' "$work/log" | sed "s/^/$name /" >>"$work/rates"
  done
done
python3 - "$work/rates" <<'PY'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    name, ms, _ = line.split()
    rows.setdefault(name, []).append(float(ms))
base = statistics.median(rows["base"])
print("| variant | runs (ms/step) | median (ms/step) | against base |")
print("|---|---|---|---|")
for name, values in rows.items():
    m = statistics.median(values)
    print(f"| {name} | {' / '.join(f'{v:.1f}' for v in values)} | {m:.1f} | {100 * (m / base - 1):+.1f} % |")
PY
