#!/usr/bin/env python3
"""The mean force on a rigid rod while it tunnels through a slab, against cavity-expansion theory.

From a run's history.csv (`heterosph simulate` or a campaign job): the rod's momentum change while
its tip is between two calibres into the slab and two calibres short of the rear face (after the
front crater forms, before the rear face scabs), and the tunnelling force of Forrestal et al. (1994)
with Frew et al.'s (1998) strength coefficient, F = (pi d^2 / 4) (S f_c + N* rho V^2),
S = 82.6 (f_c / 1 MPa)^-0.544, N* = (8 psi - 1) / (24 psi^2) for an ogive of calibre-radius-head psi,
at the mean speed of the window.

Usage: scripts/reproduce/tunnel-force.py HISTORY.csv MASS_KG DIAMETER_M CRH THICKNESS_M FC_PA DENSITY_KG_M3
(docs/VALIDATION.md: the Hanchak slab, 0.5 0.0254 3 0.178 48e6 2440). Standard library only."""
import csv
import math
import sys


def main():
    path = sys.argv[1]
    mass, d, crh, thickness, fc, rho = map(float, sys.argv[2:8])
    rows = list(csv.DictReader(open(path)))
    tip0 = float(rows[0]["projectile_tip_z_m"])
    front = tip0  # the rod starts touching the struck face
    window = []
    for r in rows:
        depth = front - float(r["projectile_tip_z_m"])
        if 2 * d <= depth <= thickness - 2 * d:
            window.append((float(r["time_s"]), float(r["projectile_velocity_z_m_s"]), depth))
    if len(window) < 2:
        sys.exit(f"{path}: the rod never tunnelled between {2 * d} m and {thickness - 2 * d} m")
    (t0, v0, z0), (t1, v1, z1) = window[0], window[-1]
    # The rod flies in -z: its speed falls as v_z rises towards 0.
    force = mass * (v1 - v0) / (t1 - t0)
    speed = 0.5 * (abs(v0) + abs(v1))
    s = 82.6 * (fc / 1e6) ** -0.544
    n = (8 * crh - 1) / (24 * crh * crh)
    theory = math.pi * d * d / 4 * (s * fc + n * rho * speed * speed)
    print(
        f"{path}: tip {z0 * 1e3:.0f}-{z1 * 1e3:.0f} mm, speed {abs(v0):.1f} -> {abs(v1):.1f} m/s: "
        f"mean force {force / 1e3:.1f} kN; cavity expansion {theory / 1e3:.1f} kN (S {s:.2f}, N* {n:.3f}); "
        f"ratio {force / theory:.3f}"
    )


if __name__ == "__main__":
    main()
