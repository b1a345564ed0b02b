#!/usr/bin/env python3
"""The Cornell box final gather's error over several photon maps and gather
streams, split into the gather's own noise and the rest (the map's error and
any bias), against tests/data/radiance/cornell_irradiance.txt.

Stream k of a map traces the 14 points after k x 14 other lines (the same
points): the gather's random numbers run on from one input line to the
next, so each copy of the points is an independent gather of the same map.

  scripts/gather_streams_cornell.py [--ad 4096] [--streams 8] [--n 50]
      [--slowlight target/release/slowlight] MAP.tpm... [-- EXTRA rtrace options]

Maps as scripts/compare_radiance_cornell.py makes them:
  slowlight mkpmap -apt mS.tpm 1m 2.99792458e11 -apr S examples/cornell/cornell.rad

Prints, per map, each stream's RMS error over the 14 points (mean of R, G,
B), the RMS of the streams' mean (what is left without gather noise) and
the RMS over the points of the streams' standard deviation (the gather's
own noise), with the per-point values; then the mean, median, range and
pooled RMS over every map and stream.
"""

import argparse
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def rms(e):
    return math.sqrt(sum(x * x for x in e) / len(e))


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("maps", nargs="+")
    ap.add_argument("--ad", type=int, default=4096)
    ap.add_argument("--streams", type=int, default=8)
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--slowlight", default=str(ROOT / "target" / "release" / "slowlight"))
    a = ap.parse_args(argv)

    pts, ref = [], []
    for line in (ROOT / "tests" / "data" / "radiance" / "cornell_irradiance.txt").read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        w = line.split()
        pts.append(" ".join(w[:6]))
        ref.append(float(w[6]))
    m, k = len(pts), a.streams
    errors = {}
    for mp in a.maps:
        cmd = [a.slowlight, "rtrace", "-h", "-I", "-ab", "1", "-ad", str(a.ad), *extra, "-ap", mp, str(a.n), str(ROOT / "examples" / "cornell" / "cornell.rad")]
        r = subprocess.run(cmd, input="\n".join(pts * k) + "\n", capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"{' '.join(cmd)} failed:\n{r.stderr}")
        v = [sum(map(float, l.split()[:3])) / 3 for l in r.stdout.splitlines() if l.strip()]
        if len(v) != m * k:
            sys.exit(f"{mp}: expected {m * k} values, found {len(v)}")
        es = [[v[s * m + i] / ref[i] - 1 for i in range(m)] for s in range(k)]
        errors[mp] = es
        mean = [sum(e[i] for e in es) / k for i in range(m)]
        sd = [math.sqrt(sum((e[i] - mean[i]) ** 2 for e in es) / (k - 1)) if k > 1 else 0.0 for i in range(m)]
        print(f"{Path(mp).name}: streams {' '.join(f'{100 * rms(e):.2f}' for e in es)} %; "
              f"streams' mean {100 * rms(mean):.3f} %, gather noise {100 * rms(sd):.3f} %")
        print("  mean  " + " ".join(f"{100 * x:+.2f}" for x in mean))
        print("  s.d.  " + " ".join(f"{100 * x:.2f}" for x in sd))
    rs = sorted(rms(e) for es in errors.values() for e in es)
    pooled = rms([x for es in errors.values() for e in es for x in e])
    print(f"-ad {a.ad}, N = {a.n}, {len(a.maps)} maps x {k} streams: RMS mean {100 * sum(rs) / len(rs):.3f} %, "
          f"median {100 * rs[len(rs) // 2]:.3f} %, range {100 * rs[0]:.2f}-{100 * rs[-1]:.2f} %, pooled {100 * pooled:.3f} %")


if __name__ == "__main__":
    main()
