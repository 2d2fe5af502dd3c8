#!/usr/bin/env python3
"""Prints a markdown table of the runs under a directory, for docs/RESULTS.md: each DIR/*/result.json
(`heterosph simulate --out DIR/NAME`) or DIR/jobs/*/result.json (a campaign). Reads the result record's
schema versions 2 and 3 (src/record.rs) and refuses any other.
Usage: scripts/reproduce/summarize-runs.py results/field-types"""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "results/field-types")
print("| run | stop | wall (s) | V_r (m/s) | damaged | mean D | cracks | deleted | A | 4-fold share | energy error / E0 |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for result in sorted([*root.glob("*/result.json"), *root.glob("jobs/*/result.json")]):
    r = json.loads(result.read_text())
    if r.get("schema_version") not in (2, 3):
        sys.exit(f"{result}: schema version {r.get('schema_version', 1)}; this script reads versions 2 and 3")
    if r["status"] != "ok":
        print(f"| {result.parent.name} | failed: {r['failure']['kind']} | {r['wall_time_s']:.0f} | | | | | | | | |")
        continue
    m, s = r["metrics"], r["summary"]
    p, d, e = m["projectile"] or {}, m["damage"], s["energy"]
    balance = (e["kinetic_j"] + e["projectile_kinetic_j"] + e["internal_j"] + e["viscous_j"] + e["hourglass_j"]
               + e["contact_j"] - e["boundary_work_j"] - e["initial_j"])
    stop = s["stop_reason"]["kind"] + (f" ({s['stop_reason'].get('detail')})" if s["stop_reason"].get("detail") else "")
    spectrum = m.get("angular_spectrum") or {}
    print(f"| {result.parent.name} | {stop} | {r['wall_time_s']:.0f} | {p.get('residual_velocity_m_s') or float('nan'):.1f} "
          f"| {100 * d['damaged_fraction_1']:.2f} % | {100 * d['mean_damage_1']:.2f} % | {d['crack_count']} "
          f"| {d['deleted_particles']} | {m['symmetry']['asymmetry_index']:.3g} "
          f"| {spectrum.get('fourfold_fraction_1', float('nan')):.3f} | {balance / e['initial_j']:.2e} |")
