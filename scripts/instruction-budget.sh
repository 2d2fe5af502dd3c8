#!/usr/bin/env bash
# Instructions a step, function by function (valgrind's callgrind), of one scene: the scene is run to
# two end times and the counts differenced, so that the setup drops out. Instruction counts do not
# depend on the machine's load, where timings here wander by up to 1.8x (docs/PERFORMANCE.md).
# callgrind runs about 25 times slower than native: the paper target to 1.2 and 3.5 us takes ~2 min.
# Usage: scripts/instruction-budget.sh BIN SCENE.toml [T1 T2]   (end times in s; default 1.2e-6 3.5e-6)
set -euo pipefail
bin=$1 scene=$2 t1=${3:-1.2e-6} t2=${4:-3.5e-6}
command -v valgrind >/dev/null || { echo "instruction-budget.sh: needs valgrind" >&2; exit 1; }
work=$(mktemp -d -t heterosph-budget.XXXXXX)
trap 'rm -rf "$work"' EXIT
for t in "$t1" "$t2"; do
  # Both end times, and the output interval no longer than the shorter one (the scene check wants it).
  sed -e "s/^end_time_s = .*/end_time_s = $t/" -e "s/^output_interval_s = .*/output_interval_s = $t1/" \
    "$scene" >"$work/scene-$t.toml"
  valgrind --tool=callgrind --callgrind-out-file="$work/cg-$t" \
    "$bin" simulate "$work/scene-$t.toml" --threads 1 --out "$work/out-$t" >"$work/log-$t" 2>&1 &
done
wait
for t in "$t1" "$t2"; do
  grep -q ' steps to ' "$work/log-$t" || { echo "run to $t s failed:" >&2; cat "$work/log-$t" >&2; exit 1; }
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
a, b = counts(t1), counts(t2)
total = (b.get("PROGRAM TOTALS", 0) - a.get("PROGRAM TOTALS", 0)) / n
print(f"{n} steps between the runs; {total / 1e6:.1f} M instructions a step")
rows = sorted(((b[k] - a.get(k, 0)) / n, k) for k in b if k != "PROGRAM TOTALS")
for per_step, name in reversed(rows):
    if per_step >= 0.005 * total:
        print(f"{per_step / 1e6:10.1f} M  {100 * per_step / total:5.1f} %  {name}")
EOF
