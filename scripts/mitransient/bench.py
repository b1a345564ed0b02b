#!/usr/bin/env python3
"""The timed run of the issue "Animation and analysis": the Cornell box's
transient cube, 256² pixels × 300 bins of 0.05 ns (0–15 ns), by mitransient
(transient path tracing, 1024 spp, CPU llvm_ad_rgb) and by slowlight
(`mkpmap -apt` then `render --times`), one after the other in the same run,
each as a child process timed by wall clock, with its CPU time (user +
system, less sensitive to other jobs on a shared machine) and peak RSS
(wait4).

  slowlight    mkpmap -apt MAP PHOTONS 2.99792458e11 cornell.rad
               render MAP cornell.rad -vf cornell.vf -x S -y S
                      --times 0..15ns:300 --clock C [--render-args] -o cube.npy
               (time = both commands; the photon map is part of the cost)
  mitransient  render_reference.py --spp 1024 --size S --clock C --seed 1000
               (time = the whole process, Python start-up and the LLVM JIT
               included; its render-only time is printed too)

With --ref REF.npy (a converged cube from render_reference.py, other seeds)
both cubes are compared against it with compare.py, so "slowlight ≤ 1/10 of
mitransient's time at equal or lower error" can be read off one report. The
reference's own noise (known from the two spp counts, variance ∝ 1/spp) is
taken out of the cube RMS errors, and the spp at which mitransient would
match slowlight's error is printed.

Usage: bench.py [--size 256] [--bins 300] [--bin-ns 0.05] [--spp 1024]
       [--photons 2m] [--render-args "-N 100"] [--clock world|camera]
       [--slowlight target/release/slowlight] [--ref ref.npy]
       [--workdir target/mitransient-bench] [--json bench.json]
"""

import argparse
import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import compare  # noqa: E402
import cornell_scene  # noqa: E402


def timed(cmd, log):
    """Runs cmd; returns (wall s, peak RSS MiB, CPU s = user + system).
    Exits on failure. The file system is synced first, so that the kernel
    writing back an earlier program's outputs (a cube is 236 MB) is not
    counted against the next one."""
    print("$ " + " ".join(shlex.quote(str(c)) for c in cmd), file=sys.stderr, flush=True)
    os.sync()
    with open(log, "w") as f:
        t = time.perf_counter()
        p = subprocess.Popen([str(c) for c in cmd], stdout=f, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"bench.py: {cmd[0]} failed (exit {os.waitstatus_to_exitcode(status)}); see {log}")
    return wall, usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--bins", type=int, default=300)
    ap.add_argument("--bin-ns", type=float, default=0.05)
    ap.add_argument("--spp", type=int, default=1024, help="mitransient samples per pixel")
    ap.add_argument("--photons", default="2m")
    ap.add_argument("--render-args", default="", help="extra `slowlight render` options, e.g. \"-N 200 --spp 4\"")
    ap.add_argument("--clock", choices=["world", "camera"], default="world")
    ap.add_argument("--slowlight", default=str(cornell_scene.ROOT / "target" / "release" / "slowlight"))
    ap.add_argument("--ref", help="converged reference cube to compare both against")
    ap.add_argument("--workdir", default=str(cornell_scene.ROOT / "target" / "mitransient-bench"))
    ap.add_argument("--json", help="write timings and metrics here")
    a = ap.parse_args(argv)
    if not Path(a.slowlight).exists():
        sys.exit(f"bench.py: {a.slowlight} not found (cargo build --release)")
    work = Path(a.workdir)
    work.mkdir(parents=True, exist_ok=True)
    t1 = a.bins * a.bin_ns
    load = os.getloadavg()[0]

    tpm, ours, mt = work / "cornell.tpm", work / "slowlight.npy", work / f"mitransient{a.spp}.npy"
    tpm.unlink(missing_ok=True)  # mkpmap refuses to overwrite
    mk = timed([a.slowlight, "mkpmap", "-apt", tpm, a.photons, repr(cornell_scene.C_MM_PER_S), cornell_scene.RAD],
               work / "mkpmap.log")
    rd = timed([a.slowlight, "render", tpm, cornell_scene.RAD, "-vf", cornell_scene.VF, "-x", a.size, "-y", a.size,
                "--times", f"0..{t1:g}ns:{a.bins}", "--clock", a.clock, *shlex.split(a.render_args), "-o", ours],
               work / "render.log")
    mi = timed([sys.executable, HERE / "render_reference.py", "--spp", a.spp, "--size", a.size, "--bins", a.bins,
                "--bin-ns", a.bin_ns, "--clock", a.clock, "--seed", 1000, "-o", mt], work / "mitransient.log")
    mi_render = json.loads(mt.with_suffix(".json").read_text())["seconds_render"]
    ours_s, ours_cpu = mk[0] + rd[0], mk[2] + rd[2]
    res = {
        "size": a.size, "bins": a.bins, "bin_ns": a.bin_ns, "clock": a.clock, "load_average_at_start": load,
        "slowlight": {"photons": a.photons, "render_args": a.render_args, "mkpmap_s": mk[0], "render_s": rd[0],
                      "total_s": ours_s, "cpu_s": ours_cpu, "peak_rss_mib": max(mk[1], rd[1])},
        "mitransient": {"spp": a.spp, "total_s": mi[0], "render_s": mi_render, "cpu_s": mi[2], "peak_rss_mib": mi[1]},
        "time_ratio": ours_s / mi[0], "time_ratio_render_only": ours_s / mi_render, "cpu_ratio": ours_cpu / mi[2],
    }
    print(f"slowlight    {ours_s:8.1f} s (mkpmap {mk[0]:.1f} s + render {rd[0]:.1f} s), CPU {ours_cpu:.1f} s, "
          f"peak RSS {max(mk[1], rd[1]):.0f} MiB")
    print(f"mitransient  {mi[0]:8.1f} s (render {mi_render:.1f} s), CPU {mi[2]:.1f} s, peak RSS {mi[1]:.0f} MiB")
    print(f"load average at the start {load:.2f} on {os.cpu_count()} CPUs; CPU-time ratio {ours_cpu / mi[2]:.4f}")
    print(f"time ratio slowlight/mitransient = {res['time_ratio']:.4f} (1/{1 / res['time_ratio']:.1f}); "
          f"vs render only {res['time_ratio_render_only']:.4f}  [{'ok' if res['time_ratio'] <= 0.1 else 'MISSED'}: ≤ 1/10]")
    if a.ref:
        ref, t0, dt, _ = compare.load(a.ref)
        res["metrics"] = {}
        for name, path in (("slowlight", ours), (f"mitransient {a.spp} spp", mt)):
            cube, t0c, dtc, _ = compare.load(path)
            if abs(t0c - t0) > 1e-9 or abs(dtc - dt) > 1e-9 * dt:
                sys.exit(f"bench.py: {path} and {a.ref} have different time bins")
            res["metrics"][name] = compare.compare(cube, ref, t0, dt)
            print(compare.report(name, res["metrics"][name]))
        ref_spp = json.loads(Path(a.ref).with_suffix(".json").read_text()).get("spp")
        if ref_spp:
            ref_spp *= (ref.shape[0] // a.size) ** 2  # box-averaged down: more samples per pixel
            # Path-tracing variance ∝ 1/spp with independent seeds, so
            # rms(mt, ref)² = k (1/spp + 1/ref_spp) gives the reference's own
            # noise k/ref_spp, which is removed from both errors.
            rms = {n: m["rms_relative"] for n, m in res["metrics"].items()}
            mt_rms = rms[f"mitransient {a.spp} spp"]
            ref_var = mt_rms ** 2 / (1 / a.spp + 1 / ref_spp) / ref_spp
            true = {n: max(r ** 2 - ref_var, 0.0) ** 0.5 for n, r in rms.items()}
            ours_true, mt_true = true["slowlight"], true[f"mitransient {a.spp} spp"]
            equal_spp = a.spp * (mt_true / ours_true) ** 2 if ours_true > 0 else float("inf")
            res["reference_noise_relative"] = ref_var ** 0.5
            res["rms_relative_vs_truth"] = true
            res["mitransient_spp_at_slowlight_error"] = equal_spp
            print(f"reference's own noise {ref_var ** 0.5:.4f} (relative RMS, from its {ref_spp} spp); without it: "
                  f"slowlight {ours_true:.4f}, mitransient {mt_true:.4f} "
                  f"[{'ok' if ours_true <= mt_true else 'MISSED'}: equal or lower error]; "
                  f"mitransient reaches slowlight's error at ≈ {equal_spp:.0f} spp")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
