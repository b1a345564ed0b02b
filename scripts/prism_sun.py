#!/usr/bin/env python3
"""The sun through the prism1/prism2 windows of the corpus, by Radiance's rule.

Radiance's m_direct.c gives an eye ray that meets a prism coef x the value
along its redirection. This script evaluates that rule for the corpus's
prism1 and prism2 dioramas (prism.cal with A1..A4 = 1.52 .2 .1 .2, turned
-rz 90; the 1 deg `bigsun` of sunset_sky.rad, L = 2.5e4) without the virtual
sources Radiance's rtrace uses:

  J:   d(omega) behind the prism / d(omega) in the room for each segment at
       the sun's direction (central differences); the constants of
       scripts/data/corpus/prism*_rule.rad.
  E:   the direct irradiance the redirected sun gives at the points of
       scripts/data/corpus/CASE.pts: a Monte Carlo over eye directions in a
       1.5 deg cone around the sun's image, each kept if it passes the wall's
       opening (x = -8 .. -8.2, y 1..4, z 1..2) both ways and its redirection
       falls within the sun's disc. Lit points only (others print 0).

prism.cal is transcribed from Radiance's lib (prism.cal, Greg Ward 1991);
its `if(a, b, c)` is b where a > 0, and a division by zero is Radiance's
compute error (no redirection). Not part of the test suite; results in
docs/corpus-accuracy.md.

    python3 scripts/prism_sun.py [SAMPLES]     # default 160000 per point
"""
import math
import sys
from pathlib import Path

import numpy as np

A1, A2, A3, A4 = 1.52, .2, .1, .2
SUN = np.array([-9.338e-01, -3.5e-01, 1e-03])
SUN /= np.linalg.norm(SUN)
SUN_R, SUN_L = math.radians(0.5), 2.5e4
DATA = Path(__file__).resolve().parent / "data" / "corpus"


def Sqrt(x):
    return math.sqrt(x) if x > 0 else 0.0


def dtrans(c1, c2):
    c1i, c2i = math.sqrt(1 + (c1 * c1 - 1) / A1 / A1), math.sqrt(1 + (c2 * c2 - 1) / A1 / A1)
    return 8 * A1 * A1 * (c1 * c1i * c2 * c2i / ((A1 * c1 + c1i) * (A1 * c2 + c2i)) ** 2 +
                          1 / c1 / c1i / c2 / c2i / ((A1 / c1 + 1 / c1i) * (A1 / c2 + 1 / c2i)) ** 2)


def segment(D, seg):
    """prism.cal's coef and unit direction of segment 1 or 2 for the ray
    direction D in the function's frame; (0, None) where it fails."""
    Dx, Dy, Dz = D
    try:
        cos_p = Sqrt(1 - Dx * Dx)
        t = A2 / (A3 if seg == 1 else A4) / cos_p
        sin_a = math.sqrt(t * t / (1 + t * t)) * (1 if seg == 1 else -1)
        frac = (A3 if seg == 1 else A4) / (A3 + A4)
        cos_a = Sqrt(1 - sin_a * sin_a)
        stb = lambda sta, ca, sa: ca * sta - sa * math.sqrt(A1 * A1 - sta * sta)
        sin_ai = Dz / cos_p
        cos_ai = Sqrt(1 - sin_ai ** 2)
        sin_bo = stb(sin_ai, cos_a, sin_a)
        cos_bo = Sqrt(1 - sin_bo ** 2)
        sin_bi = -Dz / cos_p * cos_a - Sqrt(1 - (Dz / cos_p) ** 2) * sin_a
        cos_bi = Sqrt(1 - sin_bi ** 2)
        sin_ao = stb(sin_bi, cos_a, -sin_a)
        cos_ao = Sqrt(1 - sin_ao ** 2)
        if Dy > 0:
            coef = frac * (dtrans(cos_ai, cos_bo) if 1 - abs(sin_bo) > 0 else 0)
            d = (Dx, (cos_a * cos_bo - sin_a * sin_bo) * cos_p, (sin_a * cos_bo + cos_a * sin_bo) * cos_p)
        else:
            coef = frac * (0 if Dy * cos_a + Dz * sin_a > 0 else (dtrans(cos_bi, cos_ao) if 1 - abs(sin_ao) > 0 else 0))
            d = (Dx, -cos_ao * cos_p, -sin_ao * cos_p)
    except ZeroDivisionError:
        return 0.0, None
    d = np.array(d)
    n = np.linalg.norm(d)
    return (coef, d / n) if coef > 0 and n > 0 else (0.0, None)


# -rz 90: the function's frame to the world and back.
def to_world(v):
    return np.array([-v[1], v[0], v[2]])


def to_func(v):
    return np.array([v[1], -v[0], v[2]])


def redirect(D, seg):
    """World eye direction D -> (coef, world direction towards the light)."""
    c, d = segment(to_func(D), seg)
    return c, (None if d is None else to_world(d))


def image(seg):
    """The eye direction that sees the sun's centre through `seg`."""
    c, q = redirect(-SUN, seg)  # the light's path reversed: the rule is reciprocal
    return c, -q


def jacobian(seg, h=1e-6):
    _, D0 = image(seg)
    a = np.cross(D0, [0, 0, 1])
    a /= np.linalg.norm(a)
    b = np.cross(D0, a)
    nrm = lambda v: v / np.linalg.norm(v)
    da = (redirect(nrm(D0 + h * a), seg)[1] - redirect(nrm(D0 - h * a), seg)[1]) / (2 * h)
    db = (redirect(nrm(D0 + h * b), seg)[1] - redirect(nrm(D0 - h * b), seg)[1]) / (2 * h)
    return np.linalg.norm(np.cross(da, db))


def in_hole(p):
    return 1 <= p[1] <= 4 and 1 <= p[2] <= 2


def irradiance(P, N, segs, samples, rng):
    total = 0.0
    for seg in segs:
        _, D0 = image(seg)
        cmax = math.cos(math.radians(1.5))
        a = np.cross(D0, [0, 0, 1])
        a /= np.linalg.norm(a)
        b = np.cross(D0, a)
        acc = 0.0
        for _ in range(samples):
            ct = 1 - rng.random() * (1 - cmax)
            st, ph = math.sqrt(1 - ct * ct), 2 * math.pi * rng.random()
            D = ct * D0 + st * (math.cos(ph) * a + math.sin(ph) * b)
            cos_f = D @ N
            if cos_f <= 0 or D[0] >= 0:
                continue
            W = P + (-8.1 - P[0]) / D[0] * D  # on the window
            if not (in_hole(W) and in_hole(P + (-8.0 - P[0]) / D[0] * D)):
                continue
            c, d = redirect(D, seg)
            if d is None or d @ SUN < math.cos(SUN_R) or not in_hole(W + (-0.1 / d[0]) * d):
                continue
            acc += c * SUN_L * cos_f
        total += acc / samples * 2 * math.pi * (1 - cmax)
    return total


def main():
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 160000
    for seg in (1, 2):
        c, D0 = image(seg)
        print(f"segment {seg}: coef {c:.5f}, eye direction {np.round(D0, 4)}, J = {jacobian(seg):.5f}")
    rng = np.random.default_rng(1)
    for case, segs in (("prism1", [1]), ("prism2", [1, 2])):
        pts = [list(map(float, l.split("#")[0].split())) for l in (DATA / f"{case}.pts").read_text().splitlines()
               if l.split("#")[0].strip()]
        vals = [irradiance(np.array(p[:3]), np.array(p[3:]), segs, samples, rng) for p in pts]
        print(case, " ".join(f"{v:.4f}" for v in vals), flush=True)


if __name__ == "__main__":
    main()
