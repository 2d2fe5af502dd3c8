#!/usr/bin/env python3
"""Which way the radial cracks of a run point, relative to the block's edges.

From each run's result.json (`heterosph simulate` or a campaign job's): the angular damage profile
the metrics record (`metrics.angular_spectrum.profile`, mean damage per 5 degree bin between one and
six rod diameters from the axis, counter-clockwise from +x), and from it

- the 4-fold pattern's orientation: the phase of the profile's k = 4 Fourier mode over 4, in [0, 90)
  degrees; 0 puts the arms along the block's edges (and a regular lattice's axes), 45 along its
  diagonals;
- the k = 4 mode's amplitude over the profile's mean: how strongly the damage keeps to that cross
  (the record's `fourfold_amplitude_1` from schema version 5, recomputed here for older records);
- the strongest bins, in degrees.

Usage: scripts/reproduce/crack-directions.py RESULT.json [RESULT.json ...]   (standard library only)"""
import json
import math
import sys


def main():
    print("run | V_r (m/s) | 4-fold orientation (deg) | k=4 amplitude / mean | strongest bins (deg)")
    for path in sys.argv[1:]:
        result = json.load(open(path))
        metrics = result["metrics"]
        spectrum = metrics["angular_spectrum"]
        profile = spectrum["profile"]
        bins = len(profile)
        mean = sum(profile) / bins
        re = sum(v * math.cos(2 * math.pi * 4 * b / bins) for b, v in enumerate(profile))
        im = sum(v * math.sin(2 * math.pi * 4 * b / bins) for b, v in enumerate(profile))
        # The bins' centres lie half a bin past their lower edges.
        orientation = (math.degrees(math.atan2(im, re)) / 4 + 180 / bins) % 90
        amplitude = 2 * math.hypot(re, im) / bins / mean if mean > 0 else 0.0
        strongest = sorted(range(bins), key=lambda b: -profile[b])[:8]
        angles = ", ".join(f"{(b + 0.5) * 360 / bins:.0f}" for b in sorted(strongest))
        v_r = metrics["projectile"]["residual_velocity_m_s"]
        print(
            f"{path} | {v_r:.1f} | {orientation:.1f} | {amplitude:.3f} | {angles}"
        )


if __name__ == "__main__":
    main()
