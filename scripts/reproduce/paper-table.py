#!/usr/bin/env python3
"""Markdown tables of a campaign's statistics per field type, for docs/RESULTS.md.

Usage: scripts/reproduce/paper-table.py results/paper   (after `heterosph export results/paper --format csv`)
Prints, per metric, mean ± std, the Student-t 95 % interval, the 5/50/95 % quantiles and the
Mann-Whitney / KS p-values against the homogeneous jobs.
"""
import csv
import sys
from pathlib import Path

METRICS = [
    ("residual_velocity_m_s", "residual velocity V_r (m/s)", "{:.2f}"),
    ("asymmetry_index_1", "asymmetry index A, particle level", "{:.3g}"),
    ("coarse_asymmetry_index_1", "asymmetry index A, smoothed over the projectile radius", "{:.3g}"),
    ("fourfold_fraction_1", "4-fold share of the angular damage spectrum", "{:.3f}"),
    ("damaged_fraction_1", "damaged fraction (D >= 0.9)", "{:.4%}"),
    ("rear_spall_area_m2", "rear spall area (mm^2)", "mm2"),
    ("crack_count_1", "crack count", "{:.2f}"),
]
FIELDS = ["homogeneous", "random", "depth_projection", "laminar_projection", "transition_layer"]


def fmt(value, style):
    v = float(value)
    if style == "mm2":
        return f"{v * 1e6:.0f}"
    return style.format(v)


def p(value):
    return "" if value == "" else f"{float(value):.2g}"


def main(directory):
    rows = list(csv.DictReader(open(Path(directory) / "stats.csv")))
    for metric, title, style in METRICS:
        print(f"\n**{title}**\n")
        print("| field type | n | mean ± std | 95 % CI of the mean | 5 / 50 / 95 % | MW p | KS p |")
        print("|---|---|---|---|---|---|---|")
        for field in FIELDS:
            for r in rows:
                if r["field"] != field or r["metric"] != metric:
                    continue
                f = lambda k: fmt(r[k], style)
                print(
                    f"| {field} | {r['n']} | {f('mean')} ± {f('std')} | {f('ci95_lo')} to {f('ci95_hi')} "
                    f"| {f('p05')} / {f('p50')} / {f('p95')} | {p(r['mann_whitney_p'])} | {p(r['ks_p'])} |"
                )


if __name__ == "__main__":
    main(sys.argv[1])
