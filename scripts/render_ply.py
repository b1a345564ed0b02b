#!/usr/bin/env python3
"""Renders a slowlight point cloud (PLY from `slowlight points`) to a PNG.

Usage: scripts/render_ply.py cloud.ply out.png [--view x|y|z] [--size 800]

A minimal viewer (numpy + Pillow): an orthographic projection along the
chosen axis, nearest points drawn last, each point in its stored colour
(viridis over time of flight). Not part of the test suite.
"""
import argparse
import sys

import numpy as np
from PIL import Image


def read_ply(path):
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline().decode("ascii", "replace").strip()
            header.append(line)
            if line == "end_header":
                break
        if "format binary_little_endian 1.0" not in header:
            sys.exit(f"{path}: expected a binary little-endian PLY")
        n = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
        types = {"float": "<f4", "uchar": "u1", "double": "<f8", "int": "<i4"}
        fields = [(l.split()[2], types[l.split()[1]]) for l in header if l.startswith("property")]
        return np.frombuffer(f.read(), dtype=np.dtype(fields), count=n)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ply")
    ap.add_argument("png")
    ap.add_argument("--view", default="z", choices="xyz")
    ap.add_argument("--size", type=int, default=800)
    a = ap.parse_args()
    v = read_ply(a.ply)
    axes = {"x": ("z", "y", "x"), "y": ("x", "z", "y"), "z": ("x", "y", "z")}[a.view]
    u, w, d = (v[k].astype(np.float64) for k in axes)
    if a.view == "z":
        u = -u  # look along +z as the Cornell camera does: +x to the left
    lo_u, hi_u, lo_w, hi_w = u.min(), u.max(), w.min(), w.max()
    s = (a.size - 1) / max(hi_u - lo_u, hi_w - lo_w, 1e-9)
    px = ((u - lo_u) * s).astype(int)
    py = (a.size - 1 - (w - lo_w) * s).astype(int)
    order = np.argsort(-d)  # far first
    img = np.zeros((a.size, a.size, 3), np.uint8)
    rgb = np.stack([v["red"], v["green"], v["blue"]], 1)
    img[py[order], px[order]] = rgb[order]
    Image.fromarray(img).save(a.png)
    print(f"wrote {a.png} ({len(v)} points)")


if __name__ == "__main__":
    main()
