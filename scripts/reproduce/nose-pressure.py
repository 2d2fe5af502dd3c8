#!/usr/bin/env python3
"""The pressure of the concrete ahead of a tunnelling rod's nose, from a run's ParaView frames.

`heterosph simulate SCENE --vtk-every N --out DIR` writes DIR/vtk/particles.pvd and projectile.pvd.
For every frame whose rod tip is between two and five calibres into the slab (the window of
tunnel-force.py), the mean pressure of the particles still in the body or the comminuted zone (not
debris) within one rod radius of the tip and ahead of it, and the same within two radii, against
S f_c of cavity expansion (Frew et al. 1998, S = 82.6 (f_c / 1 MPa)^-0.544), the quasi-static part of
the cavity's radial stress.

Usage: scripts/reproduce/nose-pressure.py DIR DIAMETER_M FC_PA   (docs/VALIDATION.md: 0.0254 48e6).
The rod flies in -z from the struck face. Standard library only."""
import base64
import re
import struct
import sys
from pathlib import Path


def arrays(path):
    """The named Float32 arrays of one .vtp frame (binary, base64 inline, a UInt64 byte count)."""
    text = Path(path).read_text()
    out = {}
    for name, data in re.findall(r'<DataArray type="Float32" Name="([^"]+)"[^>]*format="binary">([^<]*)<', text):
        raw = base64.b64decode(data.strip())
        (size,) = struct.unpack("<Q", raw[:8])
        out[name] = struct.unpack(f"<{size // 4}f", raw[8 : 8 + size])
    return out


def frames(pvd):
    text = Path(pvd).read_text()
    return [(float(t), Path(pvd).parent / f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', text)]


def main():
    out, d, fc = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    radius = d / 2
    particles, rod = frames(out / "vtk/particles.pvd"), frames(out / "vtk/projectile.pvd")
    front = None
    rows = []
    for (t, pf), (_, rf) in zip(particles, rod):
        tip = arrays(rf)["Points"][0:3]
        if front is None:
            front = tip[2]  # the rod starts touching the struck face
        depth = front - tip[2]
        if not (2 * d <= depth <= 5 * d):
            continue
        a = arrays(pf)
        x, p, active, comminuted = a["Points"], a["pressure_pa"], a["active_1"], a["comminuted_1"]
        sums = {1: [0.0, 0], 2: [0.0, 0]}
        for i in range(len(p)):
            if active[i] == 0.0 and comminuted[i] == 0.0:
                continue
            dx, dy, dz = x[3 * i] - tip[0], x[3 * i + 1] - tip[1], x[3 * i + 2] - tip[2]
            if dz > 0.0:
                continue  # behind the tip
            r2 = dx * dx + dy * dy + dz * dz
            for k in sums:
                if r2 <= (k * radius) ** 2:
                    sums[k][0] += p[i]
                    sums[k][1] += 1
        rows.append((t, depth, sums))
    if not rows:
        sys.exit(f"{out}: no frame with the tip 2-5 calibres deep")
    s = 82.6 * (fc / 1e6) ** -0.544
    for k in (1, 2):
        total = sum(r[2][k][0] for r in rows)
        count = sum(r[2][k][1] for r in rows)
        mean = total / count if count else float("nan")
        print(
            f"{out}: within {k} rod radius ahead of the tip, {len(rows)} frames, {count / len(rows):.1f} particles a frame: "
            f"mean pressure {mean / 1e6:.1f} MPa = {mean / (s * fc):.2f} S f_c (S f_c {s * fc / 1e6:.0f} MPa)"
        )


if __name__ == "__main__":
    main()
