#!/usr/bin/env python3
"""Markdown tables of a campaign's statistics per field type, for docs/RESULTS.md.

Usage: scripts/reproduce/paper-table.py results/paper   (after `heterosph export results/paper --format csv`)
Prints, per metric, each group's n, mean ± std and Student-t 95 % interval of the mean, then against
the null group (the homogeneous material on jittered packings): Mann-Whitney and KS p-values and the
difference of the means with its Welch 95 % interval, and whether it lies beyond the null's noise;
and the difference from the regular homogeneous run (one simulation, so no p-value). Then the power
statement: the difference each group size detects against the null's spread. With `[null]
fields_on_packings = true` (replicate r of each field on the null's packing r), also the paired
differences field - null per packing, from summary.csv. Last, each group's mean energy partition
at the end time, from the jobs' result.json (each distinct simulation once).
"""
import csv
import json
import math
import sys
import tomllib
from pathlib import Path

METRICS = [
    ("residual_velocity_m_s", "residual velocity V_r (m/s)", "{:.2f}"),
    ("asymmetry_index_1", "asymmetry index A, particle level", "{:.4f}"),
    ("coarse_asymmetry_index_1", "asymmetry index A, smoothed over the projectile radius", "{:.4f}"),
    ("fourfold_fraction_1", "4-fold share of the angular damage spectrum", "{:.3f}"),
    ("damaged_fraction_1", "damaged fraction (D >= 0.9)", "{:.4f}"),
    ("major_crack_count_1", "major cracks (connected cracked sets spanning two projectile diameters)", "{:.2f}"),
    ("major_crack_area_m2", "major crack area, cracked volume / spacing (m^2)", "{:.4f}"),
    ("interface_share_1", "share of the crack on the field's interfaces", "{:.3f}"),
    ("null_interface_share_1", "the null runs' share on the same interfaces", "{:.3f}"),
    ("interface_excess_1", "interface share less the null runs' share", "{:+.3f}"),
    ("energy_error_1", "largest energy balance error / E0", "{:.2e}"),
]
FIELDS = ["null", "homogeneous", "random", "depth_projection", "laminar_projection", "transition_layer"]
# Two-sided 5 % test with 80 % power, normal approximation: z_0.975 + z_0.8.
Z_SUM = 1.959964 + 0.841621


def value(text, style):
    return "" if text == "" else style.format(float(text))


def p(text):
    return "" if text == "" else f"{float(text):.2g}"


def main(directory):
    rows = list(csv.DictReader(open(Path(directory) / "stats.csv")))
    by = {(r["field"], r["metric"]): r for r in rows}
    for metric, title, style in METRICS:
        if not any(m == metric for _, m in by):
            continue
        print(f"\n**{title}**\n")
        print(
            "| field type | n | mean ± std | 95 % CI of the mean | vs null: MW p | KS p "
            "| difference [95 % CI] | beyond the noise | vs homogeneous |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for field in FIELDS:
            r = by.get((field, metric))
            if r is None:
                continue
            f = lambda k: value(r[k], style)
            ci = f"{f('ci95_lo')} to {f('ci95_hi')}" if r["ci95_lo"] not in ("", "NaN") else ""
            std = "" if r["std"] in ("", "NaN") else f" ± {f('std')}"
            effect = ""
            if r["effect_vs_null"] != "":
                effect = f"{f('effect_vs_null')} [{f('effect_vs_null_ci95_lo')}, {f('effect_vs_null_ci95_hi')}]"
            beyond = {"true": "**yes**", "false": "no"}.get(r["beyond_null_noise"], "")
            h = by.get(("homogeneous", metric))
            versus = ""
            if h is not None and field not in ("homogeneous", "null"):
                versus = value(str(float(r["mean"]) - float(h["mean"])), style)
            print(
                f"| {field} | {r['n']} | {f('mean')}{std} | {ci} | {p(r['null_mann_whitney_p'])} "
                f"| {p(r['null_ks_p'])} | {effect} | {beyond} | {versus} |"
            )
    print("\n**Power against the null** (two-sided 5 %, power 80 %, normal approximation): the least")
    print("difference of the means a field group of n detects against the null group of n_0 is")
    print("(z_0.975 + z_0.8) sqrt(s^2/n + s_0^2/n_0), taking the field's spread s equal to the null's s_0.\n")
    print("| metric | null n_0 | null std s_0 | field n | detectable difference | in units of s_0 |")
    print("|---|---|---|---|---|---|")
    for metric, title, style in METRICS:
        null = by.get(("null", metric))
        fields = [by[(f, metric)] for f in FIELDS[2:] if (f, metric) in by]
        if null is None or not fields or null["std"] in ("", "NaN"):
            continue
        n0, s0 = int(null["n"]), float(null["std"])
        n = min(int(r["n"]) for r in fields)
        delta = Z_SUM * s0 * math.sqrt(1 / n + 1 / n0)
        units = Z_SUM * math.sqrt(1 / n + 1 / n0)
        print(f"| {metric} | {n0} | {value(str(s0), style)} | {n} | {value(str(delta), style)} | {units:.2f} |")

    paired(directory)
    energy(directory)


# Student-t 97.5 % quantiles by degrees of freedom, for the paired intervals (n - 1 = 1..30).
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042]


def paired(directory):
    rows = [r for r in csv.DictReader(open(Path(directory) / "summary.csv")) if r["status"] == "ok"]
    null = {r["replicate"]: r for r in rows if r["field"] == "null"}
    fields = [r for r in rows if r["field"] in FIELDS[2:]]
    campaign = tomllib.load(open(Path(directory) / "campaign.toml", "rb"))
    if not null or not fields or not campaign.get("null", {}).get("fields_on_packings", False):
        return
    print("\n**Paired against the null on the same packing** (field - null of replicate r; mean, Student-t")
    print("95 % interval of the mean difference, and its standard deviation)\n")
    print("| metric | field type | n | mean difference [95 % CI] | std | beyond the noise |")
    print("|---|---|---|---|---|---|")
    for metric, title, style in METRICS[:7]:
        for field in FIELDS[2:]:
            d = [float(r[metric]) - float(null[r["replicate"]][metric]) for r in fields
                 if r["field"] == field and r["replicate"] in null]
            d = [v for v in d if math.isfinite(v)]
            if len(d) < 2 or len(d) > len(T975) + 1:
                continue
            mean = sum(d) / len(d)
            std = math.sqrt(sum((v - mean) ** 2 for v in d) / (len(d) - 1))
            half = T975[len(d) - 2] * std / math.sqrt(len(d))
            beyond = "**yes**" if abs(mean) > half else "no"
            f = lambda v: value(str(v), style)
            print(f"| {metric} | {field} | {len(d)} | {f(mean)} [{f(mean - half)}, {f(mean + half)}] | {f(std)} | {beyond} |")


# Columns of the energy table: title and the value of a result's summary.energy (J).
ENERGY = [
    ("lost by the rod", lambda e, p: e["initial_j"] - e["projectile_kinetic_j"]),
    ("internal", lambda e, p: e["internal_j"]),
    ("of it plastic", lambda e, p: p["plastic_j"]),
    ("compaction", lambda e, p: p["compaction_j"]),
    ("fracture", lambda e, p: p["fracture_j"]),
    ("target kinetic", lambda e, p: e["kinetic_j"]),
    ("contact", lambda e, p: e["contact_j"]),
    ("of it particle damping", lambda e, p: p["particle_damping_j"]),
    ("viscous", lambda e, p: e["viscous_j"]),
    ("hourglass", lambda e, p: e["hourglass_j"]),
    ("balance error", lambda e, p: e["kinetic_j"] + e["projectile_kinetic_j"] + e["internal_j"] + e["viscous_j"]
     + e["hourglass_j"] + e["contact_j"] - e["boundary_work_j"] - e["initial_j"]),
]


def energy(directory):
    groups, seen = {}, set()
    for path in sorted(Path(directory).glob("jobs/*/result.json")):
        r = json.load(open(path))
        if r["status"] != "ok":
            continue
        e = r["summary"]["energy"]
        # The homogeneous replicates are copies of one simulation: count it once.
        key = (r["field"], e["projectile_kinetic_j"], e["internal_j"])
        if key in seen:
            continue
        seen.add(key)
        groups.setdefault(r["field"], []).append([f(e, e["partition"]) for _, f in ENERGY])
    print("\n**Energy partition at the end time** (mean per run, J)\n")
    print("| group | n | " + " | ".join(t for t, _ in ENERGY) + " |")
    print("|---|---|" + "---|" * len(ENERGY))
    for field in FIELDS:
        runs = groups.get(field)
        if runs:
            means = [sum(c) / len(runs) for c in zip(*runs)]
            print(f"| {field} | {len(runs)} | " + " | ".join(f"{m:.0f}" for m in means) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
