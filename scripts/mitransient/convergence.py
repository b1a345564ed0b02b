#!/usr/bin/env python3
"""Convergence of progressive passes against mitransient (issue "Scale",
target "Convergence"): the Cornell cube of bench.py (256² pixels × 300 bins
of 0.05 ns, world clock, defaults) rendered with `--passes P` for each P,
and by mitransient at each spp, every run timed as a child process (wall
and CPU = user + system, wait4), each cube compared with compare.py against
a converged reference (another seed range).

  slowlight    mkpmap -apt MAP PHOTONS 2.99792458e11 cornell.rad   (once)
               render MAP cornell.rad -vf cornell.vf -x S -y S
                      --times 0..15ns:300 --passes P -o passP.npy
               (time of a row = mkpmap + that render)
  mitransient  render_reference.py --spp N --seed 1000 --passes ⌈N/1024⌉
               (the whole process, as bench.py)

The reference's own noise: mitransient is unbiased, so its relative RMS
against the reference is r² = a/spp + a/ref_spp (independent seeds). a is
fitted over the mitransient points (least squares of r² on 1/spp + 1/ref_spp);
a/ref_spp is taken out of every cube's r² for the "without the reference's
noise" column. mitransient's time is fitted as t = t0 + spp/rate over its
points, which gives (a) its error at the wall time of the largest P and
(b) the time it needs to reach that P's error (spp = a / (error without the
reference's noise)²): both extrapolated with RMS ∝ spp^-1/2.

Each cube's squared error is also split by time window (as in
docs/mitransient-comparison.md, in units of the reference's mean square),
to show where a floor sits.

Runs whose cube and timing already exist in --workdir are reused (--rerun
to force). --plot writes relative RMS against wall time, log-log (PIL).

Usage: convergence.py --ref REF.npy [--passes 1,4,16,64] [--spp 256,1024,4096]
       [--photons 2m] [--size 256] [--bins 300] [--bin-ns 0.05]
       [--render-args ""] [--workdir /tmp/converge/run] [--json out.json]
       [--plot docs/passes-convergence.png] [--plot-time wall|cpu] [--only slowlight|mitransient]
"""

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import compare  # noqa: E402
import cornell_scene  # noqa: E402
from bench import timed  # noqa: E402

WINDOWS_NS = [(0, 1), (1, 2), (2, 3), (3, 5), (5, 15)]


def window_split(cube, ref, t0, dt):
    """Squared error of cube against ref per time window over the
    non-emitter pixels, in units of the reference's mean square (they sum
    to the relative RMS squared)."""
    ref = compare.match_size(ref, cube.shape)
    emit = compare.emitter_mask(ref @ compare.LUMA)
    d = (cube[~emit].astype(np.float64) - ref[~emit]) ** 2
    norm = np.mean(ref[~emit].astype(np.float64) ** 2) * d.shape[0] * d.shape[1] * 3
    centre = t0 + (np.arange(cube.shape[2]) + 0.5) * dt
    out = {}
    for a, b in WINDOWS_NS:
        sel = (centre >= a) & (centre < b)
        out[f"{a}-{b}ns"] = float(d[:, sel].sum() / norm)
    return out


def run(cmd, work, name, out, rerun):
    """Timing of one run (cached in work/name.timing.json beside its output)."""
    cache = work / f"{name}.timing.json"
    if cache.exists() and out.exists() and not rerun:
        return json.loads(cache.read_text())
    wall, rss, cpu = timed(cmd, work / f"{name}.log")
    t = {"wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss, "load_average": os.getloadavg()[0],
         "command": " ".join(shlex.quote(str(c)) for c in cmd)}
    cache.write_text(json.dumps(t, indent=2) + "\n")
    return t


def fit_mitransient(rows, ref_spp):
    """(a, t0, rate): r² = a (1/spp + 1/ref_spp); wall = t0 + spp/rate."""
    spp = np.array([r["spp"] for r in rows], float)
    r2 = np.array([r["rms_relative"] ** 2 for r in rows])
    x = 1 / spp + 1 / ref_spp
    a = float(np.sum(x * r2) / np.sum(x * x))
    wall = np.array([r["wall_s"] for r in rows])
    if len(rows) >= 2:
        slope, t0 = np.polyfit(spp, wall, 1)
    else:
        slope, t0 = wall[0] / spp[0], 0.0
    return a, float(t0), float(1 / slope)


def plot(path, rows, mt, ref_noise, a, t0, rate, ref_spp, size, bins, key="wall_s"):
    """Log-log plot of relative RMS against wall or CPU time (PIL, no plotters)."""
    from PIL import Image, ImageDraw, ImageFont
    font_path = cornell_scene.ROOT / "assets" / "fonts" / "DejaVuSans.ttf"
    font, small = ImageFont.truetype(str(font_path), 17), ImageFont.truetype(str(font_path), 14)
    w, h, left, right, top, bottom = 900, 620, 90, 30, 50, 70
    img = Image.new("RGB", (w, h), "white")
    g = ImageDraw.Draw(img)
    pts = rows + mt
    xs = [p[key] for p in pts]
    ys = [p["rms_relative"] for p in pts] + [max(p["rms_true"], 1e-3) for p in pts] + [ref_noise]
    x0, x1 = 10 ** np.floor(np.log10(min(xs) / 1.2)), 10 ** np.ceil(np.log10(max(xs) * 1.2))
    y0, y1 = 10 ** (np.floor(np.log10(min(ys)) * 2) / 2), 10 ** (np.ceil(np.log10(max(ys)) * 2) / 2)
    X = lambda v: left + (np.log10(v) - np.log10(x0)) / (np.log10(x1) - np.log10(x0)) * (w - left - right)
    Y = lambda v: h - bottom - (np.log10(v) - np.log10(y0)) / (np.log10(y1) - np.log10(y0)) * (h - top - bottom)
    for e in range(int(np.log10(x0)), int(np.log10(x1)) + 1):
        for m in range(1, 10):
            v = m * 10.0 ** e
            if x0 <= v <= x1:
                g.line([(X(v), top), (X(v), h - bottom)], fill=(225, 225, 225) if m > 1 else (190, 190, 190))
                if m in (1, 2, 5):
                    g.text((X(v), h - bottom + 8), f"{v:g}", fill="black", font=small, anchor="mt")
    for e in range(int(np.floor(np.log10(y0))), int(np.ceil(np.log10(y1))) + 1):
        for m in range(1, 10):
            v = m * 10.0 ** e
            if y0 <= v <= y1:
                g.line([(left, Y(v)), (w - right, Y(v))], fill=(225, 225, 225) if m > 1 else (190, 190, 190))
                if m in (1, 2, 3, 5):
                    g.text((left - 8, Y(v)), f"{v:g}", fill="black", font=small, anchor="rm")
    g.rectangle([left, top, w - right, h - bottom], outline="black")
    g.text((w / 2, h - 25), f"{'wall' if key == 'wall_s' else 'CPU'} time (s), mkpmap + render / whole mitransient process", fill="black",
           font=font, anchor="mm")
    label = Image.new("RGB", (300, 24), "white")
    ImageDraw.Draw(label).text((150, 12), "relative RMS", fill="black", font=font, anchor="mm")
    label = label.rotate(90, expand=True)
    img.paste(label, (10, int(top + (h - top - bottom) / 2 - 150)))
    g.text((w / 2, 22), f"Cornell cube {size}² × {bins} bins against a {ref_spp}-spp mitransient reference",
           fill="black", font=font, anchor="mm")
    blue, red, grey = (31, 90, 200), (200, 60, 40), (110, 110, 110)
    # mitransient's model, r² = a (1/spp + 1/ref_spp), over its fitted time
    ts = np.geomspace(max(x0, t0 * 1.02 if t0 > 0 else x0), x1, 200)
    spp = (ts - t0) * rate
    ok = spp > 1
    for curve, dash in ((np.sqrt(a / spp[ok] + ref_noise ** 2), False), (np.sqrt(a / spp[ok]), True)):
        line = [(X(t), Y(v)) for t, v in zip(ts[ok], curve) if y0 <= v <= y1]
        for i in range(len(line) - 1):
            if not dash or i % 6 < 3:
                g.line([line[i], line[i + 1]], fill=red, width=2)
    yn = Y(ref_noise)
    for xa in range(left, w - right, 12):
        g.line([(xa, yn), (xa + 6, yn)], fill=grey, width=2)
    g.text((w - right - 6, yn - 4), f"reference's own noise {ref_noise:.3f}", fill=grey, font=small, anchor="rb")
    for series, colour, label in ((rows, blue, lambda p: f"{p['passes']}"), (mt, red, lambda p: f"{p['spp']}")):
        prev = None
        for p in series:
            cx, cy, ct = X(p[key]), Y(p["rms_relative"]), Y(max(p["rms_true"], 1e-3))
            if prev:
                g.line([prev, (cx, cy)], fill=colour, width=2)
            prev = (cx, cy)
            g.ellipse([cx - 6, cy - 6, cx + 6, cy + 6], fill=colour)
            g.ellipse([cx - 5, ct - 5, cx + 5, ct + 5], outline=colour, width=2)
            g.text((cx + 9, cy - 9), label(p), fill=colour, font=small, anchor="lb")
    lx, ly = left + 16, h - bottom - 130
    g.rectangle([lx - 8, ly - 10, lx + 430, ly + 92], fill="white", outline=(190, 190, 190))
    g.ellipse([lx, ly - 6, lx + 12, ly + 6], fill=blue)
    g.text((lx + 20, ly), "slowlight --passes P (label P), 2M photons a pass", fill="black", font=small, anchor="lm")
    g.ellipse([lx, ly + 18, lx + 12, ly + 30], fill=red)
    g.text((lx + 20, ly + 24), "mitransient (label spp); line: a/spp fit", fill="black", font=small, anchor="lm")
    g.ellipse([lx + 1, ly + 43, lx + 11, ly + 53], outline="black", width=2)
    g.text((lx + 20, ly + 48), "hollow: without the reference's noise (dashed: fit)", fill="black", font=small,
           anchor="lm")
    g.text((lx + 20, ly + 72), "filled: against the reference as measured", fill="black", font=small, anchor="lm")
    img.save(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ref", required=True)
    ap.add_argument("--passes", default="1,4,16,64")
    ap.add_argument("--spp", default="256,1024,4096")
    ap.add_argument("--photons", default="2m")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--bins", type=int, default=300)
    ap.add_argument("--bin-ns", type=float, default=0.05)
    ap.add_argument("--render-args", default="")
    ap.add_argument("--slowlight", default=str(cornell_scene.ROOT / "target" / "release" / "slowlight"))
    ap.add_argument("--workdir", default="/tmp/converge/run")
    ap.add_argument("--only", choices=["slowlight", "mitransient"], help="run only these (reuse the others)")
    ap.add_argument("--rerun", action="store_true")
    ap.add_argument("--json")
    ap.add_argument("--plot")
    ap.add_argument("--plot-time", choices=["wall", "cpu"], default="wall", help="the plot's time axis")
    a = ap.parse_args(argv)
    work = Path(a.workdir)
    work.mkdir(parents=True, exist_ok=True)
    passes = [int(p) for p in a.passes.split(",")]
    spps = [int(s) for s in a.spp.split(",")]
    t1 = a.bins * a.bin_ns

    runs = []
    if a.only != "mitransient":
        tpm = work / "cornell.tpm"
        if a.rerun or not (work / "mkpmap.timing.json").exists():
            tpm.unlink(missing_ok=True)  # mkpmap refuses to overwrite
        run([a.slowlight, "mkpmap", "-apt", tpm, a.photons, repr(cornell_scene.C_MM_PER_S), cornell_scene.RAD],
            work, "mkpmap", tpm, a.rerun)
        for p in passes:
            t = run([a.slowlight, "render", tpm, cornell_scene.RAD, "-vf", cornell_scene.VF, "-x", a.size, "-y",
                     a.size, "--times", f"0..{t1:g}ns:{a.bins}", *shlex.split(a.render_args), "--passes", p,
                     "-o", work / f"pass{p}.npy"], work, f"pass{p}", work / f"pass{p}.npy", a.rerun)
            print(f"slowlight --passes {p}: render {t['wall_s']:.1f} s wall, {t['cpu_s']:.1f} s CPU", flush=True)
    if a.only != "slowlight":
        for n in spps:
            t = run([sys.executable, HERE / "render_reference.py", "--spp", n, "--size", a.size, "--bins", a.bins,
                     "--bin-ns", a.bin_ns, "--seed", 1000, "--passes", max(1, -(-n // 1024)),
                     "-o", work / f"mitransient{n}.npy"], work, f"mitransient{n}", work / f"mitransient{n}.npy",
                    a.rerun)
            print(f"mitransient {n} spp: {t['wall_s']:.1f} s wall, {t['cpu_s']:.1f} s CPU", flush=True)

    ref, t0, dt, _ = compare.load(a.ref)
    ref_spp = json.loads(Path(a.ref).with_suffix(".json").read_text())["spp"]
    mk = json.loads((work / "mkpmap.timing.json").read_text())
    def scored(name):
        """The timing of run `name` and its cube's scores, if it ran."""
        if not (work / f"{name}.timing.json").exists():
            return None
        t = json.loads((work / f"{name}.timing.json").read_text())
        cube, *_ = compare.load(work / f"{name}.npy")
        return t, {"windows": window_split(cube, ref, t0, dt), **compare.compare(cube, ref, t0, dt)}

    rows, mt = [], []
    for p in passes:
        if (r := scored(f"pass{p}")):
            t, m = r
            rows.append({"passes": p, "wall_s": mk["wall_s"] + t["wall_s"], "cpu_s": mk["cpu_s"] + t["cpu_s"],
                         "render_wall_s": t["wall_s"], "load_average": t["load_average"], **m})
    for n in spps:
        if (r := scored(f"mitransient{n}")):
            t, m = r
            mt.append({"spp": n, "wall_s": t["wall_s"], "cpu_s": t["cpu_s"], "load_average": t["load_average"], **m})
    if not mt:
        sys.exit("convergence.py: no mitransient run to scale against")
    a_fit, mt_t0, rate = fit_mitransient(mt, ref_spp)
    ref_var = a_fit / ref_spp
    # The same fit per time window: the reference's noise in each window.
    x = np.array([1 / r["spp"] + 1 / ref_spp for r in mt])
    ref_var_w = {k: float(np.sum(x * [r["windows"][k] for r in mt]) / np.sum(x * x)) / ref_spp
                 for k in mt[0]["windows"]}
    for r in rows + mt:
        r["rms_true"] = max(r["rms_relative"] ** 2 - ref_var, 0.0) ** 0.5
        r["windows_true"] = {k: max(v - ref_var_w[k], 0.0) for k, v in r["windows"].items()}
    cpu_rate = np.polyfit([r["spp"] for r in mt], [r["cpu_s"] for r in mt], 1) if len(mt) >= 2 else None

    print(f"reference {a.ref}: {ref_spp} spp; its own noise {ref_var ** 0.5:.4f} relative RMS "
          f"(mitransient fit r² = {a_fit:.2f} (1/spp + 1/{ref_spp}))")
    print(f"mitransient time fit: wall = {mt_t0:.1f} s + spp / {rate:.1f} spp/s")
    print("| cube | wall | CPU | RMS | without the reference's noise | steady RMS | energy | "
          + " | ".join(w for w in mt[0]["windows"]) + " |")
    for r in rows + mt:
        name = f"slowlight --passes {r['passes']}" if "passes" in r else f"mitransient {r['spp']} spp"
        print(f"| {name} | {r['wall_s']:.1f} s | {r['cpu_s']:.1f} s | {r['rms_relative']:.4f} | {r['rms_true']:.4f} | "
              f"{r['steady_rms_relative']:.4f} | {r['energy_ratio']:.4f} | "
              + " | ".join(f"{v:.4f}" for v in r["windows"].values()) + " |")
    print("squared error by window without the reference's noise (" + ", ".join(
        f"{k} {v:.5f}" for k, v in ref_var_w.items()) + "):")
    for r in rows + mt:
        name = f"slowlight --passes {r['passes']}" if "passes" in r else f"mitransient {r['spp']} spp"
        print(f"| {name} | " + " | ".join(f"{v:.5f}" for v in r["windows_true"].values()) + " |")
    summary = {"reference": a.ref, "reference_noise_by_window": ref_var_w, "reference_spp": ref_spp, "reference_noise_relative": ref_var ** 0.5,
               "mitransient_a": a_fit, "mitransient_wall_t0_s": mt_t0, "mitransient_spp_per_s": rate,
               "slowlight": rows, "mitransient": mt}
    if rows:
        best = rows[-1]
        spp_at_time = (best["wall_s"] - mt_t0) * rate
        err_at_time = (a_fit / spp_at_time) ** 0.5 if spp_at_time > 0 else float("inf")
        spp_at_err = a_fit / best["rms_true"] ** 2 if best["rms_true"] > 0 else float("inf")
        time_at_err = mt_t0 + spp_at_err / rate
        summary.update({"mitransient_spp_in_best_wall": spp_at_time, "mitransient_error_in_best_wall": err_at_time,
                        "mitransient_spp_at_best_error": spp_at_err, "mitransient_wall_at_best_error": time_at_err})
        print(f"(a) in the {best['passes']}-pass cube's {best['wall_s']:.1f} s mitransient renders ≈ "
              f"{spp_at_time:.0f} spp: error {err_at_time:.4f} without the reference's noise, against "
              f"slowlight's {best['rms_true']:.4f} (ratio {best['rms_true'] / err_at_time:.2f})")
        print(f"(b) mitransient reaches slowlight's {best['rms_true']:.4f} at ≈ {spp_at_err:.0f} spp, ≈ "
              f"{time_at_err:.1f} s wall: {time_at_err / best['wall_s']:.2f}× the {best['passes']}-pass cube's time")
        if cpu_rate is not None:
            spp_at_cpu = (best["cpu_s"] - cpu_rate[1]) / cpu_rate[0]
            err_at_cpu = (a_fit / spp_at_cpu) ** 0.5 if spp_at_cpu > 0 else float("inf")
            summary.update({"mitransient_spp_in_best_cpu": spp_at_cpu, "mitransient_error_in_best_cpu": err_at_cpu})
            print(f"(a) in CPU time: {best['cpu_s']:.1f} s buys mitransient ≈ {spp_at_cpu:.0f} spp: error "
                  f"{err_at_cpu:.4f} (ratio {best['rms_true'] / err_at_cpu:.2f})")
            cpu_at_err = np.polyval(cpu_rate, spp_at_err)
            summary["mitransient_cpu_at_best_error"] = float(cpu_at_err)
            print(f"(b) in CPU time: ≈ {cpu_at_err:.1f} s against {best['cpu_s']:.1f} s: "
                  f"{cpu_at_err / best['cpu_s']:.2f}×")
    if a.json:
        Path(a.json).write_text(json.dumps(summary, indent=2) + "\n")
    if a.plot:
        if a.plot_time == "cpu" and cpu_rate is not None:
            mt_t0, rate = cpu_rate[1], 1 / cpu_rate[0]
        plot(a.plot, rows, mt, ref_var ** 0.5, a_fit, mt_t0, rate, ref_spp, a.size, a.bins, f"{a.plot_time}_s")


if __name__ == "__main__":
    main()
