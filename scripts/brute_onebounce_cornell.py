#!/usr/bin/env python3
"""Light of exactly one bounce at points of the Cornell box, by brute force,
independent of slowlight and Radiance (docs/radiance-comparison.md,
"Eighteenth session"): ND cosine-weighted rays from each point, and at each
diffuse hit 4 uniform lamp samples tested for occlusion against every
triangle (Moller-Trumbore in numpy). Light from the lamp itself (direct
light) is left out.

    python3 scripts/brute_onebounce_cornell.py ND [SEED] < points.txt

Input lines `x y z nx ny nz`; prints R G B, their mean and its standard
error (W/m^2). About 8 s per point at ND = 400000 (noise ~0.4 %).
"""
import re, sys, numpy as np
from pathlib import Path
SCENE = Path(__file__).resolve().parent.parent / "examples/cornell/cornell.rad"
toks = re.sub(r"#.*", "", SCENE.read_text()).split()
i, polys, mats, mod = 0, {}, {}, {}
while i < len(toks):
    m, typ, name = toks[i], toks[i + 1], toks[i + 2]; i += 3
    for _ in range(2): i += 1 + int(toks[i])
    n = int(toks[i]); vals = list(map(float, toks[i + 1:i + 1 + n])); i += 1 + n
    if typ == "polygon": polys[name] = np.array(vals).reshape(-1, 3); mod[name] = m
    elif typ == "plastic": mats[name] = np.array(vals[:3])
tris, tmat, tlamp = [], [], []
for name, v in polys.items():
    for k in range(1, len(v) - 1):
        tris.append((v[0], v[k], v[k + 1])); tmat.append(mats.get(mod[name], np.zeros(3))); tlamp.append(name == "light")
T0 = np.array([t[0] for t in tris]); E1 = np.array([t[1] - t[0] for t in tris]); E2 = np.array([t[2] - t[0] for t in tris])
TN = np.cross(E1, E2); TN /= np.linalg.norm(TN, axis=1)[:, None]
tmat = np.array(tmat); tlamp = np.array(tlamp)
def intersect(o, d, tmax, skip_lamp=False):
    """nearest hit t and triangle per ray (o, d: (n,3)); t=inf if none before tmax."""
    best = np.full(len(d), np.inf); idx = np.full(len(d), -1)
    for j in range(len(T0)):
        if skip_lamp and tlamp[j]: continue
        h = np.cross(d, E2[j]); det = h @ E1[j]
        ok = np.abs(det) > 1e-12; f = 1 / np.where(ok, det, 1)
        s = o - T0[j]; u = f * (h * s).sum(1)
        q = np.cross(s, E1[j]); v = f * (q * d).sum(1); t = f * (q @ E2[j])
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6) & (t < tmax) & (t < best)
        best = np.where(hit, t, best); idx = np.where(hit, j, idx)
    return best, idx
lamp = polys["light"]; a0, b, _, dd = lamp
area = np.linalg.norm(np.cross(b - a0, dd - a0)); nl = np.array([0.0, -1.0, 0.0])
rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 1)
ND, NS = int(sys.argv[1]), 4
for line in sys.stdin:
    x = np.array(list(map(float, line.split()[:6]))); p, n = x[:3], x[3:]
    tot = np.zeros(3); tot2 = np.zeros(3); cnt = 0
    tt_, bb_ = np.linalg.svd(np.eye(3) - np.outer(n, n))[0][:, :2].T
    for chunk in range(ND // 50000):
        m = 50000
        r1, r2 = rng.random(m), rng.random(m)
        rr, ph = np.sqrt(r1), 2 * np.pi * r2
        d = (rr * np.cos(ph))[:, None] * tt_ + (rr * np.sin(ph))[:, None] * bb_ + np.sqrt(1 - r1)[:, None] * n
        o = np.broadcast_to(p + n * 1e-3, d.shape)
        t, j = intersect(o, d, np.inf)
        val = np.zeros((m, 3))
        good = (j >= 0) & ~tlamp[np.maximum(j, 0)]
        y = o + d * np.where(np.isfinite(t), t, 0)[:, None]
        ny = TN[np.maximum(j, 0)]; ny = np.where(((ny * d).sum(1) > 0)[:, None], -ny, ny)
        ed = np.zeros(m)
        for s in range(NS):
            u, v = rng.random(m), rng.random(m)
            qpt = a0 + u[:, None] * (b - a0) + v[:, None] * (dd - a0)
            w = qpt - y; dist = np.linalg.norm(w, axis=1); w /= dist[:, None]
            cr, ce = (w * ny).sum(1), -(w @ nl)
            g = np.where((cr > 0) & (ce > 0), cr * ce / dist ** 2, 0.0)
            yo = y + ny * 1e-3
            ts, js = intersect(yo, w, dist * (1 - 1e-6), skip_lamp=True)
            ed += 100 * area * g * (js < 0) / NS
        val = np.where(good[:, None], tmat[np.maximum(j, 0)] * ed[:, None], 0)
        tot += val.sum(0); tot2 += (val ** 2).sum(0); cnt += m
    mean = tot / cnt; se = np.sqrt((tot2 / cnt - mean ** 2) / cnt)
    print(" ".join(f"{v:.5f}" for v in mean), "grey %.5f se %.5f" % (mean.mean(), se.mean()))
