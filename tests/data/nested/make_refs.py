#!/usr/bin/env python3
"""Radiance references for nested instances.

leaf.oct (a sphere), mid.oct (a floor and two instances of leaf.oct) and
top.oct (three instances of mid.oct) are frozen octrees; deep.rad places
top.oct, so its surfaces are four levels deep. Every material is a glow,
so rtrace's value names the material that was hit. Run from this folder
with Radiance 6.0a (pyradiance 1.3.1):

    PYR=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")
    PATH=$PYR/bin:$PATH RAYPATH=.:$PYR/lib python3 make_refs.py

which runs `oconv -f leaf.rad > leaf.oct`, `oconv -f mid.rad > mid.oct`,
`oconv -f top.rad > top.oct`, `oconv deep.rad > deep.oct` and, for CASE in
top and deep, `rtrace -h -ab 0 -oLNv CASE.oct < CASE.rays > CASE.out`
(distance, unperturbed normal, value; deep.oct is deleted).
"""
import math
import random
import subprocess


def oconv(args, out):
    with open(out, "wb") as f:
        subprocess.run(["oconv"] + args, stdout=f, check=True)


BOXES = [((-2, -2, 0.5), (2, 2, 2.5)), ((6, -4, 0), (14, 4, 4)), ((-2, 8, 0), (2, 12, 2))]


def deep_xf(p):
    """deep.rad's -rx 30 -t 0 0 -20."""
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    return (p[0], p[1] * c - p[2] * s, p[1] * s + p[2] * c - 20)


def rays(name, origins, n, seed, xf=lambda p: p):
    """n rays from each origin towards random points of BOXES (under xf)."""
    rnd = random.Random(seed)
    lines = []
    for o in origins:
        for k in range(n):
            lo, hi = BOXES[k % len(BOXES)]
            t = xf(tuple(rnd.uniform(lo[i], hi[i]) for i in range(3)))
            d = [t[i] - o[i] for i in range(3)]
            ln = math.sqrt(sum(x * x for x in d))
            lines.append(f"{o[0]} {o[1]} {o[2]} {d[0] / ln:.9f} {d[1] / ln:.9f} {d[2] / ln:.9f}\n")
    with open(name + ".rays", "w") as f:
        f.write("".join(lines))
    with open(name + ".rays") as fi, open(name + ".out", "w") as fo:
        subprocess.run(["rtrace", "-h", "-ab", "0", "-oLNv", name + ".oct"], stdin=fi, stdout=fo, check=True)


def main():
    oconv(["-f", "leaf.rad"], "leaf.oct")
    oconv(["-f", "mid.rad"], "mid.oct")
    oconv(["-f", "top.rad"], "top.oct")
    oconv(["deep.rad"], "deep.oct")
    origins = [(0.5, 0.3, 6), (9, 1, 7), (3, 9, 4)]
    rays("top", origins, 300, 1)
    rays("deep", [deep_xf(o) for o in origins], 300, 2, deep_xf)
    import os
    os.remove("deep.oct")


if __name__ == "__main__":
    main()
