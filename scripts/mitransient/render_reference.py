#!/usr/bin/env python3
"""Transient cube of slowlight's Cornell box rendered by mitransient
(Mitsuba 3 transient path tracing, CPU `llvm_ad_rgb` variant), in the same
layout and units as `slowlight render … --times T0..T1:N -o cube.npy`.

  -o OUT.npy   float32 (H, W, T, 3): time density of radiance averaged over
               each bin, W/sr/m^2/s; bin i covers [t0 + i·dt, t0 + (i+1)·dt).
               mitransient's film adds each path's radiance (already divided
               by spp) into the bin of its optical path length, so a bin holds
               the radiance of the paths in it (W/sr/m^2); dividing by dt (s)
               gives the density. Summed over bins × dt it is the steady
               radiance of the paths inside the window (checked and printed:
               `window/steady`, which is < 1 only by the light still in flight
               after the last bin).
  OUT.json     t0_s, dt_s, bins, clock, spp, timings (as slowlight's cube.json)
  OUT_steady.npy  float32 (H, W, 3) steady radiance W/sr/m^2 (all paths)
  --png F.png  the steady image (sRGB), to check the orientation

--clock world (default) sets camera_unwarp=True: mitransient then starts each
path's length at minus the camera ray's first-hit distance (exactly that
sample's own camera leg), so time is counted from emission to the visible
surface, as slowlight's `--clock world`. --clock camera keeps the camera leg
(what an ultrafast camera records; slowlight's `--clock camera`).

DRJIT_LIBLLVM_PATH, when unset, is pointed at a libLLVM 16–19 if one is
installed (`apt-get install libllvm19` on Debian bookworm).

--passes P renders spp/P samples P times with different seeds and averages
(same estimator; bounds memory, since mitransient holds one wavefront of
W·H·spp samples).

Usage: render_reference.py [--spp 4096] [--bins 300] [--bin-ns 0.05]
       [--t0-ns 0] [--size 128] [--clock world|camera] [--passes 1]
       [--seed 0] [--png steady.png] -o ref.npy
"""

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def use_new_llvm():
    """Points drjit at libLLVM ≥ 16 when DRJIT_LIBLLVM_PATH is unset: on
    Debian bookworm it otherwise loads LLVM 15, which aborts in code
    generation ("Cannot select … fminimum")."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return
    for v in (19, 18, 17, 16):
        for lib in (f"/usr/lib/x86_64-linux-gnu/libLLVM-{v}.so", f"/usr/lib/llvm-{v}/lib/libLLVM.so"):
            if os.path.exists(lib):
                os.environ["DRJIT_LIBLLVM_PATH"] = lib
                return


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spp", type=int, default=4096)
    ap.add_argument("--bins", type=int, default=300)
    ap.add_argument("--bin-ns", type=float, default=0.05)
    ap.add_argument("--t0-ns", type=float, default=0.0)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--clock", choices=["world", "camera"], default="world")
    ap.add_argument("--passes", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--png", help="write the steady image here (sRGB PNG)")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args(argv)
    if a.spp < 1 or a.bins < 1 or a.size < 1 or a.bin_ns <= 0 or not 1 <= a.passes <= a.spp:
        ap.error("--spp, --bins, --size and --bin-ns must be positive, 1 ≤ --passes ≤ --spp")

    t_start = time.perf_counter()
    use_new_llvm()
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import mitransient  # noqa: F401  (registers the transient plugins)
    import cornell_scene

    dt_s = a.bin_ns * 1e-9
    bin_mm = dt_s * cornell_scene.C_MM_PER_S
    per_pass = [a.spp // a.passes + (k < a.spp % a.passes) for k in range(a.passes)]
    scene = mi.load_dict(cornell_scene.scene_dict(
        a.size, a.bins, bin_mm, a.t0_ns * 1e-9 * cornell_scene.C_MM_PER_S,
        camera_unwarp=(a.clock == "world"), spp=per_pass[0]))
    t_loaded = time.perf_counter()

    cube = np.zeros((a.size, a.size, a.bins, 3), np.float64)
    steady = np.zeros((a.size, a.size, 3), np.float64)
    for k, n in enumerate(per_pass):
        st, tr = mi.render(scene, spp=n, seed=a.seed + k)
        tr = np.asarray(tr)
        # (H, W, T, C); C may carry alpha/weight channels after RGB.
        cube += tr[..., :3] * (n / a.spp)
        steady += np.asarray(st)[..., :3] * (n / a.spp)
        print(f"pass {k + 1}/{a.passes}: {n} spp, {time.perf_counter() - t_loaded:.1f} s", file=sys.stderr)
    t_done = time.perf_counter()
    if tr.shape[:3] != (a.size, a.size, a.bins):
        sys.exit(f"render_reference.py: unexpected transient shape {tr.shape}")

    density = (cube / dt_s).astype(np.float32)
    out = Path(a.output)
    np.save(out, density)
    np.save(out.with_name(out.stem + "_steady.npy"), steady.astype(np.float32))
    window = cube.sum(axis=2).mean()
    ratio = window / max(steady.mean(), 1e-300)
    rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    meta = {
        "software": f"mitransient {mitransient.__version__}, mitsuba {mi.__version__}, llvm_ad_rgb",
        "quantity": "time density of radiance, averaged over each bin",
        "unit": "W/sr/m^2/s",
        "layout": "(H, W, T, RGB), row 0 = top of the image",
        "bin_i_covers": "[t0 + i*dt, t0 + (i+1)*dt)",
        "shape": list(density.shape), "t0_s": a.t0_ns * 1e-9, "dt_s": dt_s, "bins": a.bins,
        "bin_width_opl_mm": bin_mm, "clock": a.clock, "camera_unwarp": a.clock == "world",
        "spp": a.spp, "passes": a.passes, "seed": a.seed,
        "seconds_load": t_loaded - t_start, "seconds_render": t_done - t_loaded,
        "seconds_total": t_done - t_start, "peak_rss_mib": rss_mib,
        "window_over_steady": ratio,
    }
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    if a.png:
        mi.util.write_bitmap(a.png, mi.TensorXf(steady.astype(np.float32)))
    print(f"mitransient {a.size}x{a.size}x{a.bins} bins of {a.bin_ns} ns, {a.spp} spp, {a.clock} clock: "
          f"render {t_done - t_loaded:.1f} s (total {t_done - t_start:.1f} s), peak RSS {rss_mib:.0f} MiB; "
          f"window/steady = {ratio:.4f}; wrote {out}")


if __name__ == "__main__":
    main()
