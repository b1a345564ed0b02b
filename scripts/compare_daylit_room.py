#!/usr/bin/env python3
"""Steady irradiance in examples/daylit-room (or, with --scene house, in
examples/daylit-house): slowlight against the converged Radiance reference
recorded in tests/data/radiance/daylit_{room,house}_irradiance.txt
(rtrace -ab 12 -aa 0 -ad 1000000 -lw 1e-6, several runs; each file has its
command and runs).

slowlight side: `mkpmap -apt MAP N 299792458 -apo port SCENE` (unless --map
is given), then `rtrace -h -I -ap MAP BW SCENE` with any extra flags after
`--` (e.g. `-- --gather 0`, `-- --direct photons`). With --radiance-runs K,
the reference is recomputed with K runs of Radiance (pyradiance 1.3.1
binaries; 1 CPU-minute a run for the room at -ad 1000000, 4 for the house).

Prints a Markdown table (error per point) and the summary the targets use:
median and maximum |error| over the shaded points, maximum over the sunlit
(the points Radiance's -ab 0 lights: the sun reaches them).

Usage: scripts/compare_daylit_room.py [--scene room|house] [--photons 2m]
       [--bandwidth 200] [--map FILE] [--radiance-runs K] [--ad 1000000] [-- FLAGS...]
Not part of the test suite (takes tens of seconds; Radiance takes minutes).
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
# Per scene: folder, slowlight's scene file, Radiance's files (without the
# ports: antimatter with no modifier changes nothing there), rows the sun
# lights (Radiance -ab 0 > 0).
SCENES = {
    "room": ("daylit-room", "room-scene.rad", ["sky.rad", "room.rad"], {0, 1, 2, 7}),
    "house": ("daylit-house", "house.rad", ["sky.rad", "rooms.rad"], {0, 1, 2}),
}


def run(cmd, stdin=None, env=None, cwd=None):
    p = subprocess.run(cmd, input=stdin, capture_output=True, text=True, env=env, cwd=cwd)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    return p.stdout


def grey(text):
    return [sum(float(x) for x in l.split()[:3]) / 3.0 for l in text.strip().splitlines()]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", choices=sorted(SCENES), default="room")
    ap.add_argument("--slowlight", default=os.path.join(HERE, "..", "target", "release", "slowlight"))
    ap.add_argument("--photons", default="2m")
    ap.add_argument("--bandwidth", default="200")
    ap.add_argument("--map", default=None)
    ap.add_argument("--radiance-runs", type=int, default=0)
    ap.add_argument("--ad", default="1000000")
    ap.add_argument("flags", nargs="*")
    a = ap.parse_args()
    folder, scene_file, rad_files, sunlit = SCENES[a.scene]
    room = os.path.join(HERE, "..", "examples", folder)
    ref_file = os.path.join(HERE, "..", "tests", "data", "radiance", f"daylit_{a.scene}_irradiance.txt")
    rows = [l.split() for l in open(ref_file) if l.strip() and not l.startswith("#")]
    pts = "".join(" ".join(r[:6]) + "\n" for r in rows)
    ref = [float(r[6]) for r in rows]
    if a.radiance_runs > 0:
        import pyradiance

        rbin = os.path.join(os.path.dirname(pyradiance.__file__), "bin")
        env = dict(os.environ, PATH=rbin + os.pathsep + os.environ["PATH"], RAYPATH=".:" + os.path.join(os.path.dirname(rbin), "lib"))
        with tempfile.TemporaryDirectory() as tmp:
            octree = os.path.join(tmp, "scene.oct")
            with open(octree, "w") as f:
                subprocess.run(["oconv", "-f", *rad_files], stdout=f, env=env, cwd=room, check=True)
            runs = []
            lines = pts.splitlines(keepends=True)
            for k in range(a.radiance_runs):
                order = list(range(len(lines)))
                order = order[k % len(order):] + order[: k % len(order)]  # decorrelate the runs
                out = grey(run(["rtrace", "-h", "-I", "-ab", "12", "-aa", "0", "-ad", a.ad, "-lw", "1e-6", octree],
                               "".join(lines[i] for i in order), env))
                runs.append([out[order.index(i)] for i in range(len(lines))])
            ref = [statistics.mean(v) for v in zip(*runs)]
    with tempfile.TemporaryDirectory() as tmp:
        tpm = a.map or os.path.join(tmp, "scene.tpm")
        scene = os.path.join(room, scene_file)
        if a.map is None:
            run([a.slowlight, "mkpmap", "-apt", tpm, a.photons, "299792458", "-apo", "port", scene])
        sl = grey(run([a.slowlight, "rtrace", "-h", "-I", "-ap", tpm, a.bandwidth, *a.flags, scene], pts))
    print("| point | | Radiance W/m² | slowlight W/m² | error |")
    print("|---|---|---:|---:|---:|")
    err = []
    for i, (r, s, row) in enumerate(zip(ref, sl, rows)):
        e = s / r - 1
        err.append(e)
        print(f"| {' '.join(row[:3])} | {'sunlit' if i in sunlit else 'shade'} | {r:.3f} | {s:.3f} | {100 * e:+.1f} % |")
    shade = [abs(e) for i, e in enumerate(err) if i not in sunlit]
    sun = [abs(e) for i, e in enumerate(err) if i in sunlit]
    print(f"\nshaded: median {100 * statistics.median(shade):.1f} %, max {100 * max(shade):.1f} %; "
          f"sunlit: max {100 * max(sun):.1f} % (targets 5 / 10 / 3 %)")


if __name__ == "__main__":
    main()
