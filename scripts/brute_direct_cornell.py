#!/usr/bin/env python3
"""Direct irradiance of the Cornell lamp by brute force, independent of
slowlight and Radiance (docs/radiance-comparison.md, "Update (2026-12-24)").

Reads `x y z nx ny nz` lines on stdin and prints E in W/m^2 per line: the
lamp (radiance 100 W/sr/m^2, its rectangle from examples/cornell/cornell.rad)
sampled at NS uniform points, each tested for occlusion against every other
polygon of the scene (Moller-Trumbore in numpy). Noise about 0.2 % at 400 000
points. Usage:

    python3 scripts/brute_direct_cornell.py [--samples 400000] < points.txt
"""
import argparse
import re
import sys
from pathlib import Path

import numpy as np

SCENE = Path(__file__).resolve().parent.parent / "examples/cornell/cornell.rad"


def polygons(path):
    toks = re.sub(r"#.*", "", path.read_text()).split()
    i, out = 0, {}
    while i < len(toks):
        typ, name = toks[i + 1], toks[i + 2]
        i += 3
        for _ in range(2):
            i += 1 + int(toks[i])
        n = int(toks[i])
        vals = list(map(float, toks[i + 1 : i + 1 + n]))
        i += 1 + n
        if typ == "polygon":
            out[name] = np.array(vals).reshape(-1, 3)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=400000)
    a = ap.parse_args()
    polys = polygons(SCENE)
    lamp = polys.pop("light")
    tris = [(v[0], v[k], v[k + 1]) for v in polys.values() for k in range(1, len(v) - 1)]
    rng = np.random.default_rng(1)
    a0, b, _, d = lamp
    area = np.linalg.norm(np.cross(b - a0, d - a0))
    nq = np.array([0.0, -1.0, 0.0])
    for line in sys.stdin:
        x = np.array(list(map(float, line.split()[:6])))
        p, n = x[:3], x[3:]
        u, v = rng.random(a.samples), rng.random(a.samples)
        q = a0 + u[:, None] * (b - a0) + v[:, None] * (d - a0)
        w = q - p
        dist = np.linalg.norm(w, axis=1)
        w /= dist[:, None]
        cr, ce = w @ n, -(w @ nq)
        g = np.where((cr > 0) & (ce > 0), cr * ce / dist**2, 0.0)
        vis = np.ones(a.samples, bool)
        o = p + n * 1e-3
        for t0, t1, t2 in tris:
            e1, e2 = t1 - t0, t2 - t0
            h = np.cross(w, e2)
            det = h @ e1
            ok = np.abs(det) > 1e-12
            f = 1 / np.where(ok, det, 1)
            s = o - t0
            uu = f * (h @ s)
            qv = np.cross(np.broadcast_to(s, w.shape), e1)
            vv = f * (qv * w).sum(1)
            tt = f * (qv @ e2)
            vis &= ~(ok & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (tt > 1e-6) & (tt < dist * (1 - 1e-6)))
        print(f"{100 * area * np.mean(g * vis):.4f}")


if __name__ == "__main__":
    main()
