#!/usr/bin/env python3
"""Markdown tables of a campaign's statistics per field type, for docs/RESULTS.md.

Usage: scripts/reproduce/paper-table.py results/paper   (after `heterosph export results/paper --format csv`)
Prints the claims (claims.csv: each field's comparison and the claim's verdict), then per metric
(stats.csv) each group's n, mean ± std, the interval of the mean and the prediction interval of one
more run; against the null group the design (paired on the packing where it pairs), the difference
with its interval, the correlation of the pairs, the raw, Holm and Benjamini-Hochberg p-values, the
Wilcoxon signed-rank p, TOST against the declared margin and the verdict; and the difference from the
regular homogeneous run with its prediction-interval p (outside the family). Then the power at each
margin, and each group's mean energy partition at the end time from the jobs' result.json.
"""
import csv
import json
import sys
from pathlib import Path

METRICS = [
    ("residual_velocity_m_s", "residual velocity V_r (m/s)", "{:.2f}"),
    ("coarse_asymmetry_index_1", "asymmetry index A, smoothed over the projectile radius", "{:.4f}"),
    ("asymmetry_index_1", "asymmetry index A, particle level", "{:.4f}"),
    ("fourfold_amplitude_1", "4-fold amplitude a_4 / a_0 of the angular damage profile", "{:.4f}"),
    ("damaged_fraction_1", "damaged fraction (D >= 0.9)", "{:.4f}"),
    ("major_crack_count_1", "major cracks (connected cracked sets spanning two projectile diameters)", "{:.2f}"),
    ("major_crack_area_m2", "major crack area, cracked volume / spacing (m^2)", "{:.4f}"),
    ("interface_excess_1", "interface share less the null runs' share", "{:+.3f}"),
    ("energy_error_1", "largest energy balance error / E0", "{:.2e}"),
]
FIELDS = ["null", "homogeneous", "random", "depth_projection", "laminar_projection", "transition_layer"]


def value(text, style):
    return "" if text in ("", "NaN") else style.format(float(text))


def p(text):
    if text in ("", "NaN"):
        return ""
    v = float(text)
    return f"{v:.1e}" if v < 1e-3 else f"{v:.3f}"


def interval(r, prefix, style):
    d = value(r[prefix + "difference"], style)
    if r[prefix + "ci_lo"] in ("", "NaN"):
        return d
    return f"{d} [{value(r[prefix + 'ci_lo'], style)}, {value(r[prefix + 'ci_hi'], style)}]"


def tost(r, prefix, style):
    if r[prefix + "margin"] == "" or r[prefix + "tost_p"] == "":
        return ""
    return f"{p(r[prefix + 'tost_p'])} (±{value(r[prefix + 'margin'], style.replace('+', ''))})"


def verdict(r, prefix):
    v = r[prefix + "verdict"]
    if v == "undecided at this n" and r[prefix + "n_for_margin"]:
        v += f" (n = {r[prefix + 'n_for_margin']} for 80 %)"
    return v


def claims(directory):
    path = Path(directory) / "claims.csv"
    rows = list(csv.DictReader(open(path))) if path.exists() else []
    if not rows:
        return
    styles = {m: s for m, _, s in METRICS}
    print("\n**The claims**\n")
    print("| claim | field | against | design | n | difference [95 % CI] | p | Holm p | TOST p (margin) | field's verdict | claim's verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        style = styles.get(r["metric"], "{:.4g}")
        print(
            f"| {r['claim']} | {r['field']} | {r['against']} | {r['design']} | {r['n']} | {interval(r, '', style)} "
            f"| {p(r['p'])} | {p(r['p_holm'])} | {tost(r, '', style)} | {verdict(r, '')} | **{r['claim_verdict']}** |"
        )


def main(directory):
    claims(directory)
    rows = list(csv.DictReader(open(Path(directory) / "stats.csv")))
    by = {(r["field"], r["metric"]): r for r in rows}
    for metric, title, style in METRICS:
        if not any(m == metric for _, m in by):
            continue
        print(f"\n**{title}**\n")
        print(
            "| field type | n | mean ± std | 95 % CI of the mean | 95 % prediction interval | vs null: design "
            "| difference [95 % CI] | r | p | Holm p | BH q | Wilcoxon p | TOST p (margin) | verdict "
            "| vs homogeneous: difference | p |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for field in FIELDS:
            r = by.get((field, metric))
            if r is None:
                continue
            f = lambda k: value(r[k], style)
            ci = f"{f('ci_lo')} to {f('ci_hi')}" if r["ci_lo"] not in ("", "NaN") else ""
            pi = f"{f('pi_lo')} to {f('pi_hi')}" if r["pi_lo"] not in ("", "NaN") else ""
            spread = value(r["std"], style.replace("+", ""))
            std = " (no variation)" if r["variation"] == "none" else ("" if spread == "" else f" ± {spread}")
            null = ["", "", "", "", "", "", "", "", ""]
            if r["null_design"]:
                design = r["null_design"] + (f" ({r['null_n']})" if r["null_design"] == "paired" else "")
                corr = "" if r["null_correlation"] == "" else f"{float(r['null_correlation']):.2f}"
                null = [design, interval(r, "null_", style), corr, p(r["null_p"]), p(r["null_p_holm"]),
                        p(r["null_q_bh"]), p(r["null_wilcoxon_p"]), tost(r, "null_", style), verdict(r, "null_")]
            versus = ["", ""]
            if r["homogeneous_design"]:
                versus = [value(r["homogeneous_difference"], style), p(r["homogeneous_p"])]
            print(f"| {field} | {r['n']} | {f('mean')}{std} | {ci} | {pi} | " + " | ".join(null + versus) + " |")
    print("\n**Power at the margins** (the paired t test, two-sided, at the level over the family's size, the")
    print("Bonferroni level of Holm's first step, with each field's observed spread of the paired differences:")
    print("its power to find a difference equal to the margin, and the pairs that would give 80 %)\n")
    print("| metric | margin | field type | pairs | spread of the differences | level | power at the margin | n for 80 % |")
    print("|---|---|---|---|---|---|---|---|")
    for metric, title, style in METRICS:
        for field in FIELDS[2:]:
            r = by.get((field, metric))
            if r is None or r["null_margin"] == "" or r["null_power_at_margin"] == "":
                continue
            plain = style.replace("+", "")
            print(
                f"| {metric} | {value(r['null_margin'], plain)} | {field} | {r['null_n']} | {value(r['null_spread'], plain)} "
                f"| {float(r['null_power_level']):.2g} | {float(r['null_power_at_margin']):.2f} | {r['null_n_for_margin']} |"
            )
    energy(directory)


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
