#!/usr/bin/env python3
"""Steady irradiance at 14 points of the Cornell box: slowlight's photon map
against Radiance 6.0a's photon map, both measured against a converged
Radiance path-traced reference.

Radiance comes from the binaries inside the `pyradiance==1.3.1` wheel
(installed with pip if missing). The points lie on the floor, the ceiling,
the back, left and right walls, and on faces of both blocks, 0.1 mm off the
surface along the normal (which faces into the room).

  reference  rtrace -I -ab 100 -aa 0 -ad 4·AD -as 0 -lr -100 -lw 1e-9 -ds 0.02
             -dj 1 -dt 0, each point traced REPEAT = 8 times and averaged
             (no irradiance cache: every value is its own Monte Carlo
             estimate, with about one ray per level below the first; also
             run at AD to show its convergence). -as 0: Radiance's adaptive
             super-sampling is biased low (2.5 % at the floor point behind
             the tall block). -lr -100: rtrace's default -lr -10 ends every
             path after 10 reflections whatever -ab says (1.2 % of the light
             there). The weight limit must be far below 1/AD: Radiance
             skips the indirect calculation of rays lighter than -lw, so
             -lw 1e-5 with -ad 65536 loses 1-9 % of the light.
  radiance   mkpmap -apg global.gpm 1m, then rtrace -I -ab -1 -ap global.gpm N:
             direct light by shadow rays plus the global photon map's
             irradiance at the point (Radiance's global map has no direct
             photons; -ab -1 looks it up without a final gather)
  slowlight  slowlight mkpmap -apt cornell.tpm 1m 2.99792458e11 cornell.rad,
             then slowlight rtrace -h -I -ap cornell.tpm N: direct and
             indirect light both from photons, no shadow rays

Usage: scripts/compare_radiance_cornell.py [--photons 1m] [--n 200] [--also-n 50 800]
       [--seeds 4] [--ad 8192] [--slowlight target/release/slowlight]
       [--no-build] [--markdown]

Prints per-point values and relative errors (mean of the R, G, B
irradiances) for the first seed, and the RMS relative error of each photon
map over all points and seeds (14 points alone make a noisy RMS: its
relative uncertainty is about 1/√(2·14) = 19 %, so several seeds are used).
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "examples" / "cornell" / "cornell.rad"
PYRADIANCE = "pyradiance==1.3.1"

# (surface, u, v): bilinear coordinates over the polygon's four corners, in
# the order the file lists them; chosen away from edges and block shadows'
# sharpest parts.
POINTS = [
    ("floor", 0.19, 0.18),
    ("floor", 0.73, 0.72),
    ("floor", 0.09, 0.93),
    ("floor", 0.90, 0.05),
    ("ceiling", 0.20, 0.20),
    ("ceiling", 0.80, 0.80),
    ("back_wall", 0.30, 0.50),
    ("back_wall", 0.70, 0.80),
    ("right_wall", 0.50, 0.50),
    ("left_wall", 0.50, 0.50),
    ("short_top", 0.50, 0.50),
    ("tall_top", 0.50, 0.50),
    ("short_side1", 0.50, 0.50),
    ("tall_side2", 0.50, 0.50),
]
OFFSET_MM = 0.1


def radiance_bin():
    """Directory of the Radiance binaries shipped in pyradiance, installing it if needed."""
    try:
        import pyradiance  # noqa: F401
        from importlib.metadata import version

        if version("pyradiance") != PYRADIANCE.split("==")[1]:
            raise ImportError
    except ImportError:
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", PYRADIANCE], check=True)
    import pyradiance

    b = Path(pyradiance.__file__).parent / "bin"
    if not (b / "rtrace").exists():
        sys.exit(f"{b}: no rtrace binary in the pyradiance package")
    return b


def polygons(path):
    """Name -> list of corner tuples for every polygon in a Radiance file."""
    words = []
    for line in path.read_text().splitlines():
        words += line.split("#", 1)[0].split()
    out, i = {}, 0
    while i < len(words):
        mod, kind, name = words[i : i + 3]
        i += 3
        args = []
        for _ in range(3):
            n = int(words[i])
            args.append(words[i + 1 : i + 1 + n])
            i += 1 + n
        if kind == "polygon":
            v = list(map(float, args[2]))
            out[name] = [tuple(v[k : k + 3]) for k in range(0, len(v), 3)]
    return out


REPEAT = 8


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def point_and_normal(corners, u, v):
    p0, p1, p2, p3 = corners
    p = tuple(
        (1 - u) * (1 - v) * a + u * (1 - v) * b + u * v * c + (1 - u) * v * d
        for a, b, c, d in zip(p0, p1, p2, p3)
    )
    # Newell's normal: Radiance's front side (counter-clockwise vertices).
    n = [0.0, 0.0, 0.0]
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        c = cross(a, b)
        n = [n[j] + c[j] for j in range(3)]
    length = math.sqrt(sum(x * x for x in n))
    n = tuple(x / length for x in n)
    return tuple(x + OFFSET_MM * y for x, y in zip(p, n)), n


def run(cmd, stdin=None, env=None, cwd=None):
    r = subprocess.run(cmd, input=stdin, capture_output=True, text=True, env=env, cwd=cwd)
    if r.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stderr}")
    return r.stdout


def grey_values(text, count, what):
    vals = []
    for line in text.splitlines():
        w = line.split()
        if len(w) >= 3:
            vals.append(sum(float(x) for x in w[:3]) / 3.0)
    if len(vals) != count:
        sys.exit(f"{what}: expected {count} output lines, found {len(vals)}:\n{text}")
    return vals


def rms(errors):
    return math.sqrt(sum(e * e for e in errors) / len(errors))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--photons", default="1m", help="photons in each map (Radiance's k/m suffixes)")
    ap.add_argument("--n", type=int, default=200, help="photons per density estimate")
    ap.add_argument("--also-n", type=int, nargs="*", default=[], help="more bandwidths for the RMS summary")
    ap.add_argument("--seeds", type=int, default=4, help="photon maps per program, with seeds 1..K")
    ap.add_argument("--ad", type=int, default=8192, help="ambient divisions of the convergence check (the reference uses 4x this)")
    ap.add_argument("--slowlight", default=str(ROOT / "target" / "release" / "slowlight"))
    ap.add_argument("--no-build", action="store_true", help="do not run cargo build --release first")
    ap.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    a = ap.parse_args()

    rbin = radiance_bin()
    env = dict(os.environ, PATH=f"{rbin}{os.pathsep}{os.environ.get('PATH', '')}")
    if not a.no_build:
        run(["cargo", "build", "--release", "--quiet"], cwd=ROOT)

    polys = polygons(SCENE)
    pts = [point_and_normal(polys[s], u, v) for s, u, v in POINTS]
    stdin = "".join(f"{p[0]:.4f} {p[1]:.4f} {p[2]:.4f} {n[0]:.6f} {n[1]:.6f} {n[2]:.6f}\n" for p, n in pts)
    m = len(pts)

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        oct_ = tmp / "cornell.oct"
        oct_.write_bytes(subprocess.run(["oconv", str(SCENE)], capture_output=True, env=env, check=True).stdout)
        # -dj 1: with -dj 0 each source subdivision is sampled at its centre,
        # 2 % off at points lit through penumbrae. Radiance's random numbers
        # follow the ray count, not the run: each point is traced REPEAT
        # times in one run and averaged.
        ref_opts = ["-h", "-I", "-ab", "100", "-aa", "0", "-as", "0", "-lr", "-100", "-lw", "1e-9", "-ds", "0.02", "-dj", "1", "-dt", "0"]
        repeated = "".join(line + "\n" for line in stdin.splitlines() for _ in range(REPEAT))
        refs = {}
        for ad in (a.ad, 4 * a.ad):
            cmd = ["rtrace", *ref_opts, "-ad", str(ad), str(oct_)]
            v = grey_values(run(cmd, repeated, env), m * REPEAT, "reference rtrace")
            refs[ad] = [sum(v[i * REPEAT : (i + 1) * REPEAT]) / REPEAT for i in range(m)]
        ref = refs[4 * a.ad]
        conv = [refs[a.ad][i] / ref[i] - 1 for i in range(m)]

        rad_pm, gather, sl = {}, {}, {}  # (seed, N) -> values
        bandwidths = [a.n] + [n for n in a.also_n if n != a.n]
        for seed in range(1, a.seeds + 1):
            gpm = tmp / f"global{seed}.gpm"
            run(["mkpmap", "-apg", str(gpm), a.photons, "-apr", str(seed), str(oct_)], env=env)
            tpm = tmp / f"cornell{seed}.tpm"
            run([a.slowlight, "mkpmap", "-apt", str(tpm), a.photons, "2.99792458e11", "-apr", str(seed), str(SCENE)])
            for n in bandwidths:
                cmd = ["rtrace", "-h", "-I", "-ab", "-1", "-ap", str(gpm), str(n), str(oct_)]
                rad_pm[seed, n] = grey_values(run(cmd, stdin, env), m, "Radiance -ab -1")
                if n == a.n:
                    # For scale: the same map with a final gather (-ab 1).
                    cmd = ["rtrace", "-h", "-I", "-ab", "1", "-aa", "0", "-ad", "1024", "-as", "512", "-ds", "0.02", "-dj", "1"]
                    gather[seed, n] = grey_values(run(cmd + ["-ap", str(gpm), str(n), str(oct_)], stdin, env), m, "Radiance -ab 1")
                cmd = [a.slowlight, "rtrace", "-h", "-I", "-ap", str(tpm), str(n), str(SCENE)]
                sl[seed, n] = grey_values(run(cmd, stdin), m, "slowlight rtrace")
        direct = grey_values(
            run(["rtrace", "-h", "-I", "-ab", "0", "-ds", "0.02", "-dj", "1", str(oct_)], stdin, env), m, "Radiance direct"
        )

    def errors(values, n):
        return [values[seed, n][i] / ref[i] - 1 for seed in range(1, a.seeds + 1) for i in range(m)]

    err_g = errors(gather, a.n)[:m]
    err_r = errors(rad_pm, a.n)[:m]
    err_s = errors(sl, a.n)[:m]
    # Radiance's indirect part alone: its photon estimate less the shadow-ray direct light.
    ind_ref = [ref[i] - direct[i] for i in range(m)]
    head = ["point", "reference W/m²", "direct share", "ref. conv.", "Radiance pmap + gather", "Radiance pmap", "slowlight"]
    rows = []
    for i, (s, u, v) in enumerate(POINTS):
        rows.append(
            [
                f"{s} ({u:.2f}, {v:.2f})",
                f"{ref[i]:.4f}",
                f"{direct[i] / ref[i]:.2f}",
                f"{conv[i] * 100:+.2f} %",
                f"{err_g[i] * 100:+.2f} %",
                f"{err_r[i] * 100:+.2f} %",
                f"{err_s[i] * 100:+.2f} %",
            ]
        )
    def pooled(values, n):
        e = errors(values, n)
        return f"{rms(e) * 100:.2f} % ({sum(e) / len(e) * 100:+.1f} %)"

    rows.append(
        ["RMS, seed 1", "", "", *(f"{rms(e) * 100:.2f} %" for e in (conv, err_g, err_r, err_s))]
    )
    for n in bandwidths:
        g = pooled(gather, n) if n == a.n else ""
        rows.append([f"RMS (mean), {a.seeds} seeds, N = {n}", "", "", "", g, pooled(rad_pm, n), pooled(sl, n)])
    if a.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            print("| " + " | ".join(r) + " |")
    else:
        widths = [max(len(r[k]) for r in rows + [head]) for k in range(len(head))]
        for r in [head] + rows:
            print("  ".join(c.rjust(w) for c, w in zip(r, widths)))
    print(
        f"\n{a.photons} photons, N = {a.n} (per-point columns: seed 1); reference -ad {4 * a.ad} "
        f"(ref. conv. = -ad {a.ad} against it); "
        f"mean indirect share of the reference {sum(ind_ref[i] / ref[i] for i in range(m)) / m:.2f}"
    )


if __name__ == "__main__":
    main()
