#!/usr/bin/env python3
"""How heavy a map's photons are inside a box: per source and bounce class,
their count and mean flux, and how many indirect photons carry over 5x,
10x and 30x their median flux (the heavy few that make a cube's discs).

Reads a slowlight .tpm directly (header JSON, then 28-byte photons:
position, path length, RGBE flux, packed normal, flags, source, bounce,
direction; see src/base/photon.rs). A photon counts as inside when it lies
within the box and its normal faces the box's centre, so photons on a
wall's outer face are left out. The default box is room A of
examples/daylit-house (docs/daylight.md, twenty-first session):

    scripts/photon_weights.py house.tpm
    scripts/photon_weights.py room.tpm --box 0 0 0 6 4 3

Needs numpy. Not part of the test suite.
"""
import argparse
import json
import struct
import sys

import numpy as np

PHOTON = np.dtype([("pos", "<f4", 3), ("s", "<f4"), ("rgbe", "u1", 4), ("n", "i1", 3),
                   ("flags", "u1"), ("src", "<u2"), ("bounce", "u1"), ("dir", "u1")])


def load(path):
    data = open(path, "rb").read()
    if len(data) < 20 or data[:8] != b"SLTPM\x00\r\n":
        sys.exit(f"{path}: not a slowlight .tpm file (no SLTPM magic at offset 0)")
    header_len = struct.unpack("<I", data[12:16])[0]
    try:
        header = json.loads(data[20:20 + header_len])
        stored = int(header["stored"])
    except (ValueError, KeyError) as e:
        sys.exit(f"{path}: unreadable header ({e})")
    offset = (20 + header_len + 63) // 64 * 64
    if offset + stored * PHOTON.itemsize > len(data):
        sys.exit(f"{path}: truncated: {stored} photons do not fit in {len(data)} bytes")
    return header, np.frombuffer(data, PHOTON, count=stored, offset=offset)


def flux_w(p):
    """Mean of R, G, B in W (Radiance's RGBE, mantissa decoded as is)."""
    m = p["rgbe"][:, :3].astype(np.float64)
    e = p["rgbe"][:, 3].astype(np.int64)
    scale = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0)
    return (m * scale[:, None]).mean(axis=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map")
    ap.add_argument("--box", type=float, nargs=6, default=[0, 0, 0.01, 4, 5, 3],
                    metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1"), help="scene units (default: the house's room A)")
    a = ap.parse_args()
    header, p = load(a.map)
    names = [s["name"] for s in header["sources"]]
    lo, hi = np.array(a.box[:3]), np.array(a.box[3:])
    eps = 0.002 * (hi - lo).max()  # photons on the walls themselves
    x = p["pos"].astype(np.float64)
    within = np.all((x > lo - eps) & (x < hi + eps), axis=1)
    facing = (p["n"].astype(np.float64) * ((lo + hi) / 2 - x)).sum(axis=1) > 0
    inside = within & facing & (p["src"] < len(names))
    f = flux_w(p)
    print(f"{a.map}: {header['emitted']} emitted, {header['stored']} stored; inside {a.box}: {inside.sum()}")
    print("| bounce | source | photons | mean flux W | flux W |\n|---|---|---:|---:|---:|")
    for label, b in [("0", p["bounce"] == 0), ("1", p["bounce"] == 1), ("2", p["bounce"] == 2), ("3+", p["bounce"] >= 3)]:
        for s in np.unique(p["src"][inside & b]):
            m = inside & b & (p["src"] == s)
            print(f"| {label} | {names[s]} | {m.sum()} | {f[m].mean():.3g} | {f[m].sum():.4g} |")
    ind = f[inside & (p["bounce"] >= 1)]
    if ind.size == 0:
        sys.exit("no indirect photons inside the box")
    med = np.median(ind)
    heavy = {k: int((ind > k * med).sum()) for k in (5, 10, 30)}
    share = ind[ind > 5 * med].sum() / ind.sum()
    print(f"indirect photons inside: {ind.size}, {ind.sum():.1f} W, median {med:.3g} W; "
          f"over 5x / 10x / 30x the median: {heavy[5]} / {heavy[10]} / {heavy[30]}; "
          f"flux share over 5x: {100 * share:.1f} %")


if __name__ == "__main__":
    main()
