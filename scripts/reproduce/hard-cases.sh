#!/usr/bin/env bash
# The hard cases of issue 6 at full size: every scene in campaigns/hard/ (or the NAMEs given)
# run with the release binary into results/hard/NAME/, one at a time, then a markdown table of the
# outcomes for docs/STABILITY.md. About 3 min per scene on 2 cores; the fast 10 mm variants are the
# tests (`cargo test --release -- stability`).
# Usage: scripts/reproduce/hard-cases.sh [--table-only] [NAME...]
#   --table-only  print the table of the runs already under results/hard/, running nothing
# HARD_CASES_OUT=DIR puts the runs in DIR instead of results/hard; HARD_CASES_THREADS=N runs each
# on N threads (default: all cores); HETEROSPH_BIN=PATH runs that binary instead of building one.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${HARD_CASES_OUT:-results/hard}
threads=()
[ -n "${HARD_CASES_THREADS:-}" ] && threads=(--threads "$HARD_CASES_THREADS")
table_only=false
if [ "${1:-}" = "--table-only" ]; then table_only=true; shift; fi
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for f in campaigns/hard/*.toml; do names+=("$(basename "$f" .toml)"); done
fi
if ! $table_only; then
  bin=${HETEROSPH_BIN:-target/release/heterosph}
  [ -n "${HETEROSPH_BIN:-}" ] || cargo build --release --locked --quiet
  mkdir -p "$out"
  for name in "${names[@]}"; do
    scene=campaigns/hard/$name.toml
    [ -f "$scene" ] || { echo "no scene $scene" >&2; exit 2; }
    # A run that diverges still writes its result.json (the reason is recorded there); go on.
    "$bin" simulate "$scene" "${threads[@]}" --out "$out/$name" 2>&1 | tail -2 || echo "$name: simulate failed (exit $?)" >&2
  done
fi
python3 - "$out" "${names[@]}" <<'PY'
import json, math, pathlib, sys

root, names = pathlib.Path(sys.argv[1]), sys.argv[2:]
print("| case | particles | stop | steps | wall (s) | max energy error / E0 | max speed in body (m/s) | deleted | broken bonds | V_r (m/s) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name in names:
    path = root / name / "result.json"
    if not path.exists():
        print(f"| {name} | | no result.json (setup refused or not run: see its log) | | | | | | | |")
        continue
    record = json.loads(path.read_text())
    if record.get("schema_version") != 2:
        sys.exit(f"{path}: schema version {record.get('schema_version', 1)}; this script reads version 2 (src/record.rs)")
    r = record["summary"]
    stop = r["stop_reason"]
    stop = stop["kind"] + (f" ({stop['detail']})" if stop.get("detail") else "")
    speed = max((h["max_speed_m_s"] for h in r["history"]), default=math.nan)
    p = record["metrics"].get("projectile") or {}
    print(f"| {name} | {r['discretisation']['particles']} | {stop} | {r['steps']} | {record['wall_time_s']:.1f} "
          f"| {r['max_relative_energy_error']:.2e} | {speed:.0f} | {r['deleted_particles']} | {r['broken_bonds']} "
          f"| {p.get('residual_velocity_m_s') or math.nan:.1f} |")
PY
