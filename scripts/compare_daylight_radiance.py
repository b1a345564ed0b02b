#!/usr/bin/env python3
"""Compare slowlight's daylight photon map with Radiance's rtrace in the
examples/daylit-house rooms.

Radiance side (binaries from the pyradiance wheel, `pip install
pyradiance==1.3.1`, or --radiance-bin DIR): `oconv sky.rad rooms.rad`, then
`rtrace -h -I -ab AB -aa 0 -ad AD -as AS -lw 1e-6` (no irradiance cache, so
no interpolation error; converged within about 1-2 % with the defaults).
slowlight side: `mkpmap -apt house.tpm N 299792458 -apo port house.rad`
(unless --map is given), then `rtrace -h -I -ap house.tpm BW house.rad`,
the steady irradiance. Prints one table row per point: W/m² (mean of R, G,
B) from each and their ratio, as a Markdown table.

Usage: scripts/compare_daylight_radiance.py [--slowlight PATH]
       [--radiance-bin DIR] [--photons 4m] [--bandwidth 200] [--map FILE]
       [--ab 8 --ad 2048 --as 0]
Not part of the test suite (needs Radiance binaries; takes minutes).
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
HOUSE = os.path.join(HERE, "..", "examples", "daylit-house")

# (label, x y z, normal)
POINTS = [
    ("A floor, sun patch", (2.0, 3.0, 0.02), (0, 0, 1)),
    ("A floor, shade SE", (3.6, 0.6, 0.02), (0, 0, 1)),
    ("A ceiling", (2.0, 2.5, 3.0), (0, 0, -1)),
    ("A west wall", (0.0, 2.5, 1.2), (1, 0, 0)),
    ("B floor, centre", (6.0, 2.5, 0.02), (0, 0, 1)),
    ("B floor, NW by door", (4.6, 4.2, 0.02), (0, 0, 1)),
    ("B north wall", (6.0, 5.0, 1.2), (0, -1, 0)),
    ("C floor, by door", (8.6, 1.0, 0.02), (0, 0, 1)),
    ("C floor, NE corner", (11.0, 4.0, 0.02), (0, 0, 1)),
    ("C ceiling", (10.0, 2.5, 3.0), (0, 0, -1)),
]


def find_radiance(bindir):
    if bindir:
        return bindir
    try:
        import pyradiance  # noqa: F401

        cand = os.path.join(os.path.dirname(pyradiance.__file__), "bin")
        if os.path.isdir(cand):
            return cand
    except ImportError:
        pass
    exe = shutil.which("rtrace")
    if exe:
        return os.path.dirname(exe)
    sys.exit("no Radiance found: pip install pyradiance==1.3.1 or pass --radiance-bin")


def run(cmd, stdin=None, env=None, cwd=None):
    p = subprocess.run(cmd, input=stdin, capture_output=True, text=True, env=env, cwd=cwd)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    return p.stdout


def means(text):
    rows = []
    for line in text.strip().splitlines():
        v = [float(x) for x in line.split()[:3]]
        rows.append(sum(v) / 3.0)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--slowlight", default=os.path.join(HERE, "..", "target", "release", "slowlight"))
    ap.add_argument("--radiance-bin", default=None)
    ap.add_argument("--photons", default="4m")
    ap.add_argument("--bandwidth", default="200")
    ap.add_argument("--map", default=None, help="use this .tpm instead of building one")
    ap.add_argument("--ab", default="8")
    ap.add_argument("--ad", default="2048")
    ap.add_argument("--as", dest="as_", default="0", help="Radiance -as: 0, since its adaptive super-sampling is biased low (docs/radiance-comparison.md, eighteenth session)")
    a = ap.parse_args()
    rbin = find_radiance(a.radiance_bin)
    env = dict(os.environ, PATH=rbin + os.pathsep + os.environ.get("PATH", ""))
    lib = os.path.join(os.path.dirname(rbin), "lib")  # the wheel's .cal files (rayinit.cal, skybright.cal)
    if os.path.isdir(lib):
        env["RAYPATH"] = os.pathsep.join(p for p in (".", lib, os.environ.get("RAYPATH", "")) if p)
    pts = "".join(f"{p[0]} {p[1]} {p[2]} {n[0]} {n[1]} {n[2]}\n" for _, p, n in POINTS)
    house = os.path.join(HOUSE, "house.rad")
    with tempfile.TemporaryDirectory() as tmp:
        oct_path = os.path.join(tmp, "house.oct")
        with open(oct_path, "wb") as f:
            p = subprocess.run([os.path.join(rbin, "oconv"), "-f", "sky.rad", "rooms.rad"], stdout=f,
                               stderr=subprocess.PIPE, env=env, cwd=HOUSE)
        if p.returncode != 0:
            sys.exit(f"oconv failed: {p.stderr.decode(errors='replace').strip()}")
        t0 = time.time()
        rad = means(run([os.path.join(rbin, "rtrace"), "-h", "-I", "-ab", a.ab, "-aa", "0", "-ad", a.ad,
                         "-as", a.as_, "-lw", "1e-6", oct_path], stdin=pts, env=env))
        t_rad = time.time() - t0
        tpm = a.map
        t0 = time.time()
        if tpm is None:
            tpm = os.path.join(tmp, "house.tpm")
            run([a.slowlight, "mkpmap", "-apt", tpm, a.photons, "299792458", "-apo", "port", house])
        sl = means(run([a.slowlight, "rtrace", "-h", "-I", "-ap", tpm, a.bandwidth, house], stdin=pts))
        t_sl = time.time() - t0
    print(f"Radiance rtrace -I -ab {a.ab} -aa 0 -ad {a.ad} -as {a.as_} -lw 1e-6 ({t_rad:.0f} s) vs "
          f"slowlight mkpmap {a.photons} photons -apo port, rtrace -I -ap {a.bandwidth} steady ({t_sl:.0f} s)\n")
    print("| point | x y z | Radiance W/m² | slowlight W/m² | slowlight / Radiance |")
    print("|---|---|---:|---:|---:|")
    for (label, p, _), r, s in zip(POINTS, rad, sl):
        ratio = s / r if r > 0 else float("nan")
        print(f"| {label} | {p[0]:g} {p[1]:g} {p[2]:g} | {r:.3f} | {s:.3f} | {ratio:.3f} |")


if __name__ == "__main__":
    main()
