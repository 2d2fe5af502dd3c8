#!/usr/bin/env bash
# The hard cases of issue 6 at full size: every scene in campaigns/hard/ (or the NAMEs given)
# run with the release binary into results/hard/NAME/, one at a time, then a markdown table of the
# outcomes for docs/STABILITY.md. About 3 min per scene on 2 cores.
# Usage: scripts/reproduce/hard-cases.sh [--fast] [--table-only] [NAME...]
#   --fast        the fast variants instead, as tests/it/stability.rs coarsens them (10 mm lattice,
#                 200 x 200 mm, 5 particles deep (3 for the thin plate), 120 us (60 us at 1500 m/s);
#                 the rebound's 100 mm cube to 150 us), into results/hard/fast/NAME/: seconds each
#   --table-only  print the table of the runs already there, running nothing
# HARD_CASES_OUT=DIR puts the runs in DIR instead of results/hard; HARD_CASES_THREADS=N runs each
# on N threads (default: all cores); HETEROSPH_BIN=PATH runs that binary instead of building one.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${HARD_CASES_OUT:-results/hard}
threads=()
[ -n "${HARD_CASES_THREADS:-}" ] && threads=(--threads "$HARD_CASES_THREADS")
fast=false
if [ "${1:-}" = "--fast" ]; then fast=true; out=$out/fast; shift; fi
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
    if $fast; then
      # The test's coarsening as a one-job campaign of the scene (the same keys it sets).
      size="[0.2, 0.2, 0.05]"; end=1.2e-4
      case $name in
        thin-plate) size="[0.2, 0.2, 0.03]" ;;
        impact-1500) end=6e-5 ;;
        elastic-rebound) size="[0.1, 0.1, 0.1]"; end=1.5e-4 ;;
      esac
      rm -rf "$out/$name"
      mkdir -p "$out/$name"
      cat > "$out/$name.campaign.toml" <<TOML
name = "$name-fast"
scene = "$PWD/$scene"
[set]
"block.spacing_m" = 0.01
"block.size_m" = $size
"numerics.end_time_s" = $end
"numerics.output_interval_s" = $(python3 -c "print($end / 50)")
TOML
      "$bin" submit "$out/$name.campaign.toml" "${threads[@]}" --out "$out/$name" 2>&1 | tail -1 \
        || echo "$name: submit failed (exit $?)" >&2
    else
      # A run that diverges still writes its result.json (the reason is recorded there); go on.
      "$bin" simulate "$scene" "${threads[@]}" --out "$out/$name" 2>&1 | tail -2 || echo "$name: simulate failed (exit $?)" >&2
    fi
  done
fi
python3 - "$out" "${names[@]}" <<'PY'
import json, math, pathlib, sys

root, names = pathlib.Path(sys.argv[1]), sys.argv[2:]
print("| case | particles | stop | steps | wall (s) | max energy error / E0 | max speed in body (m/s) | deleted | broken bonds | projectile speed at the end (m/s) | V_r (m/s) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for name in names:
    # simulate writes NAME/result.json; a campaign of one job (--fast) NAME/jobs/ID/result.json.
    found = sorted((root / name).glob("jobs/*/result.json")) or [root / name / "result.json"]
    path = found[0]
    if not path.exists():
        print(f"| {name} | | no result.json (setup refused or not run: see its log) | | | | | | | | |")
        continue
    record = json.loads(path.read_text())
    if record.get("schema_version") not in (2, 3):
        sys.exit(f"{path}: schema version {record.get('schema_version', 1)}; this script reads versions 2 and 3 (src/store/record.rs)")
    r = record["summary"]
    stop = r["stop_reason"]
    stop = stop["kind"] + (f" ({stop['detail']})" if stop.get("detail") else "")
    speed = max((h["max_speed_m_s"] for h in r["history"]), default=math.nan)
    p = record["metrics"].get("projectile") or {}
    last = (r["history"] or [{}])[-1].get("projectile")
    v_end = math.sqrt(sum(c * c for c in last["velocity_m_s"])) if last else math.nan
    print(f"| {name} | {r['discretisation']['particles']} | {stop} | {r['steps']} | {record['wall_time_s']:.2f} "
          f"| {r['max_relative_energy_error']:.2e} | {speed:.0f} | {r['deleted_particles']} | {r['broken_bonds']} "
          f"| {v_end:.1f} | {p.get('residual_velocity_m_s') or math.nan:.1f} |")
PY
