#!/usr/bin/env python3
"""A reference cube grown pass by pass, so that a run cut short still counts.

  render   passes K0..K1-1 of `render_reference.py --spp 1024·P --passes P
           --seed SEED` (pass k: the same `mi.render(scene, spp=1024,
           seed=SEED + k)`), each written to DIR/passK.npy (float32 time
           density, as render_reference.py's cube); existing files are kept
  combine  the mean of a base reference (render_reference.py's .npy + .json)
           and every DIR/pass*.npy, weighted by spp, written to OUT.npy with
           the base's .json (spp and seeds updated)

Usage: reference_passes.py render DIR K0 K1 [--seed 5000] [--size 256] [--bins 300] [--bin-ns 0.05]
       reference_passes.py combine DIR BASE.npy OUT.npy
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
SPP = 1024


def render(a):
    import render_reference
    render_reference.use_new_llvm()
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import mitransient  # noqa: F401  (registers the transient plugins)
    import cornell_scene
    d = Path(a.dir)
    d.mkdir(parents=True, exist_ok=True)
    dt_s = a.bin_ns * 1e-9
    scene = mi.load_dict(cornell_scene.scene_dict(a.size, a.bins, dt_s * cornell_scene.C_MM_PER_S, 0.0,
                                                  camera_unwarp=True, spp=SPP))
    for k in range(a.k0, a.k1):
        out = d / f"pass{k}.npy"
        if out.exists():
            continue
        t = time.perf_counter()
        _, tr = mi.render(scene, spp=SPP, seed=a.seed + k)
        tmp = d / "partial.npy"  # renamed when complete: no half-written pass
        np.save(tmp, (np.asarray(tr)[..., :3] / dt_s).astype(np.float32))
        tmp.rename(out)
        (d / f"pass{k}.json").write_text(json.dumps({"spp": SPP, "seed": a.seed + k,
                                                     "seconds": time.perf_counter() - t}) + "\n")
        print(f"pass {k}: seed {a.seed + k}, {time.perf_counter() - t:.1f} s", flush=True)


def combine(a):
    base = Path(a.base)
    meta = json.loads(base.with_suffix(".json").read_text())
    total = np.load(base).astype(np.float64) * meta["spp"]
    spp, seeds = meta["spp"], []
    for p in sorted(Path(a.dir).glob("pass*.npy"), key=lambda p: int(p.stem[4:])):
        info = json.loads(p.with_suffix(".json").read_text())
        total += np.load(p) * info["spp"]
        spp += info["spp"]
        seeds.append(info["seed"])
    meta.update({"spp": spp, "combined_from": {str(base): meta["spp"], "pass_seeds": seeds, "spp_each": SPP}})
    out = Path(a.out)
    np.save(out, (total / spp).astype(np.float32))
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"{out}: {spp} spp ({meta['combined_from'][str(base)]} + {len(seeds)} × {SPP}, seeds {seeds})")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render")
    r.add_argument("dir")
    r.add_argument("k0", type=int)
    r.add_argument("k1", type=int)
    r.add_argument("--seed", type=int, default=5000)
    r.add_argument("--size", type=int, default=256)
    r.add_argument("--bins", type=int, default=300)
    r.add_argument("--bin-ns", type=float, default=0.05)
    c = sub.add_parser("combine")
    c.add_argument("dir")
    c.add_argument("base")
    c.add_argument("out")
    a = ap.parse_args(argv)
    render(a) if a.cmd == "render" else combine(a)


if __name__ == "__main__":
    main()
