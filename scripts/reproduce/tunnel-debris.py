#!/usr/bin/env python3
"""What surrounds the rod's shank: from the ParaView frames of a normal-impact run
(`heterosph simulate SCENE --vtk-every N`), the particles within one spacing of the shank behind the
nose, and those of the annulus out to 2.5 spacings, with how many are still part of the body.

Usage: scripts/reproduce/tunnel-debris.py VTK_DIR SPACING_M ROD_RADIUS_M CRH SLAB_TOP_M AXIS_X_M AXIS_Y_M STEP...
(docs/VALIDATION.md: 12.7 mm Hanchak run at 434 m/s, frames 300 400 500 600).
Standard library only: the frames' binary arrays are base64 with a UInt64 byte count."""
import array, base64, math, re, struct, sys

TYPES = {"Float32": "f", "Int32": "i", "Float64": "d"}


def arrays(path):
    text = open(path).read()
    out = {}
    pattern = r'<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfComponents="(\d+)")? format="binary">([^<]*)<'
    for typ, name, comp, data in re.findall(pattern, text):
        raw = base64.b64decode(data)
        (count,) = struct.unpack("<Q", raw[:8])
        values = array.array(TYPES[typ], raw[8 : 8 + count])
        c = int(comp or 1)
        out[name] = [tuple(values[k : k + c]) for k in range(0, len(values), c)] if c > 1 else list(values)
    time_s = float(re.search(r'Name="TimeValue"[^>]*>([^<]*)<', text).group(1))
    return out, time_s


def main():
    d, dx, a, crh, top, xc, yc = sys.argv[1], *map(float, sys.argv[2:8])
    nose = a * math.sqrt(4 * crh - 1)  # ogive length
    for step in sys.argv[8:]:
        p, t = arrays(f"{d}/particles_{int(step):08d}.vtp")
        rod, _ = arrays(f"{d}/projectile_{int(step):08d}.vtp")
        rod_z = [q[2] for q in rod["Points"]]
        tip, tail = min(rod_z), max(rod_z)
        shank = {"within one spacing": [], "annulus to 2.5 spacings": []}
        for x, active in zip(p["Points"], p["active_1"]):
            if not (tip + nose + dx < x[2] < min(tail, top)):
                continue
            r = math.hypot(x[0] - xc, x[1] - yc)
            if r < a + dx:
                shank["within one spacing"].append((r, active))
            elif r < a + 2.5 * dx:
                shank["annulus to 2.5 spacings"].append((r, active))
        print(f"step {step}, t {t * 1e6:.0f} us, tip {tip * 1e3:.1f} mm above the rear face")
        for name, found in shank.items():
            if found:
                radii = [r for r, _ in found]
                body = sum(1 for _, act in found if act > 0.5)
                print(f"  {name}: {len(found)} particles, {body} in the body, r {min(radii) * 1e3:.1f}-{max(radii) * 1e3:.1f} mm")


if __name__ == "__main__":
    main()
