#!/usr/bin/env bash
# Instructions a step, function by function (valgrind's callgrind), of one scene: the scene is run to
# two end times and the counts differenced, so that the setup drops out. Instruction counts do not
# depend on the machine's load, where timings here wander by up to 1.8x (docs/PERFORMANCE.md).
# callgrind runs about 25 times slower than native: the paper target to 1.2 and 3.5 us takes ~1.5 min.
# Usage: scripts/perf/instruction-budget.sh BIN SCENE.toml [T1 T2]   (end times in s; default 1.2e-6 3.5e-6)
set -euo pipefail
[ $# -ge 2 ] || { sed -n 's/^# Usage: //p' "$0" >&2; exit 2; }
bin=$1 scene=$2 t1=${3:-1.2e-6} t2=${4:-3.5e-6}
for tool in valgrind callgrind_annotate python3; do
  command -v "$tool" >/dev/null || { echo "instruction-budget.sh: needs $tool" >&2; exit 1; }
done
[ "$t1" != "$t2" ] || { echo "instruction-budget.sh: the two end times must differ" >&2; exit 2; }
work=$(mktemp -d -t heterosph-budget.XXXXXX)
# On any exit, the runs still under callgrind go too (they ignore the terminal's interrupt).
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$work"' EXIT
for t in "$t1" "$t2"; do
  # Both end times, and the output interval no longer than the shorter one (the scene check wants it).
  sed -e "s/^end_time_s *= .*/end_time_s = $t/" -e "s/^output_interval_s *= .*/output_interval_s = $t1/" \
    "$scene" >"$work/scene-$t.toml"
  # A scene whose end time the pattern missed would run to its own, for hours under callgrind.
  grep -q "^end_time_s = $t\$" "$work/scene-$t.toml" ||
    { echo "instruction-budget.sh: no 'end_time_s = ...' line in $scene to set" >&2; exit 1; }
  valgrind --tool=callgrind --callgrind-out-file="$work/cg-$t" \
    "$bin" simulate "$work/scene-$t.toml" --threads 1 --out "$work/out-$t" >"$work/log-$t" 2>&1 &
done
wait
for t in "$t1" "$t2"; do
  grep -q 'stop: end_time' "$work/log-$t" || { echo "run to $t s did not reach its end time:" >&2; cat "$work/log-$t" >&2; exit 1; }
  callgrind_annotate --threshold=100 "$work/cg-$t" >"$work/annotated-$t"
done
python3 - "$work" "$t1" "$t2" <<'EOF'
import re, sys
work, t1, t2 = sys.argv[1:]
def steps(t):
    return int(re.search(r"(\d+) steps to", open(f"{work}/log-{t}").read()).group(1))
def counts(t):
    out = {}
    for line in open(f"{work}/annotated-{t}"):
        m = re.match(r"\s*([\d,]+) \([ \d.]+%\)\s+(.*?)(?: \[.*\])?$", line)
        if m:
            name = m.group(2).split(":", 1)[-1] if m.group(2).startswith("???:") else m.group(2)
            out[name] = out.get(name, 0) + int(m.group(1).replace(",", ""))
    return out
n = steps(t2) - steps(t1)
if n <= 0:
    sys.exit(f"instruction-budget.sh: the runs to {t1} and {t2} s took the same number of steps")
a, b = counts(t1), counts(t2)
total = (b.get("PROGRAM TOTALS", 0) - a.get("PROGRAM TOTALS", 0)) / n
print(f"{n} steps between the runs; {total / 1e6:.1f} M instructions a step")
rows = sorted(((b[k] - a.get(k, 0)) / n, k) for k in b if k != "PROGRAM TOTALS")
for per_step, name in reversed(rows):
    if per_step >= 0.005 * total:
        print(f"{per_step / 1e6:10.1f} M  {100 * per_step / total:5.1f} %  {name}")
EOF
