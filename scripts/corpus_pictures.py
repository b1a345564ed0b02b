#!/usr/bin/env python3
"""Steady frames of each corpus scene beside Radiance's rpict of the same view.

For every case of scripts/corpus_accuracy.py (the dioramas of Radiance's
test/renders and the office): slowlight's `mkpmap` (2M photons) and steady
`rpict -ap MAP 200 --shadow-samples 16` (otherwise its defaults), and Radiance 6.0a's `rpict
@render.opt -ab 2` (from pyradiance 1.3.1), both from the case's rif view
(its first `view` line) at the same size, both shown at one exposure
(`ra_ppm -e`) that puts the median of Radiance's frame at 0.3 (the rifs'
EXP suit the original sunset.hdr, not the corpus's stand-in sky). Each pair goes to docs/corpus-pictures/CASE.jpg, and the
script prints the Markdown for docs/corpus-pictures.md.

    python3 scripts/corpus_pictures.py                 # every case, ~30 min on 2 cores
    python3 scripts/corpus_pictures.py mirror office   # some
    python3 scripts/corpus_pictures.py --size 256 --no-build

Not part of the test suite. Work files (maps, octrees, frames) go to
CORPUS_WORK (default /tmp/corpus-pictures); Radiance's frames are cached
there by view and size.
"""
import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("CORPUS_WORK", "/tmp/corpus-pictures")
sys.path.insert(0, str(Path(__file__).resolve().parent))
import corpus_accuracy as ca  # noqa: E402

OUT = ca.REPO / "docs" / "corpus-pictures"
RIF = {"office": "officeday.rif"}
# Radiance's indirect settings for its frames (its own picture, not a reference).
RAD_OPTS = "-ab 2 -ad 1024 -as 256 -aa 0.1 -ar 64".split()


def rif_view(case):
    """The rif's first view (its options as a list)."""
    folder, _ = ca.case_files(case)
    text = (folder / RIF.get(case, f"{case}.rif")).read_text().replace("\\\n", " ")
    view = re.search(r"^view\s*=\s*\S+\s+(.*)$", text, re.M)
    if not view:
        raise SystemExit(f"{case}: no view in its rif")
    return view.group(1).split()


def median_exposure(hdr, env):
    """The exposure in stops (ra_ppm's `-e +N`) that puts the frame's median brightness at 0.3."""
    import numpy as np
    raw = subprocess.run(["pvalue", "-h", "-H", "-b", "-df", str(hdr)], env=env, capture_output=True, check=True).stdout
    v = np.frombuffer(raw, dtype=np.float32)
    med = float(np.median(v[v > 0])) if (v > 0).any() else 1.0
    return f"{np.log2(0.3 / med):+.2f}"


def to_ppm(hdr, exposure, env):
    ppm = hdr.with_suffix(".ppm")
    with open(ppm, "wb") as f:
        subprocess.run(["ra_ppm", "-e", exposure, str(hdr)], stdout=f, env=env, check=True)
    return ppm


def side_by_side(case, left, right, notes, out):
    from PIL import Image, ImageDraw
    a, b = Image.open(left), Image.open(right)
    h = max(a.height, b.height)
    pad = 22
    img = Image.new("RGB", (a.width + b.width + 8, h + 3 * pad), "white")
    img.paste(a, (0, pad))
    img.paste(b, (a.width + 8, pad))
    d = ImageDraw.Draw(img)
    d.text((4, 4), f"{case}: slowlight", fill="black")
    d.text((a.width + 12, 4), "Radiance rpict", fill="black")
    for k, line in enumerate(notes):
        d.text((4, h + pad + 4 + 18 * k), line, fill="black")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.jpg")
    img.save(tmp, quality=88)
    tmp.replace(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cases", nargs="*")
    ap.add_argument("--size", type=int, default=256, help="-x and -y (default 256)")
    ap.add_argument("--photons", default="2m")
    ap.add_argument("-n", type=int, default=200)
    ap.add_argument("--no-build", action="store_true")
    a = ap.parse_args()
    cases = a.cases or list(ca.CASES)
    unknown = [c for c in cases if c not in ca.CASES]
    if unknown:
        raise SystemExit(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(ca.CASES)}")
    if not a.no_build:
        subprocess.run(["cargo", "build", "--release"], cwd=ca.REPO, check=True)
    exe = str(ca.REPO / "target" / "release" / "slowlight")
    env = ca.radiance_env()
    ca.WORK.mkdir(parents=True, exist_ok=True)
    rows = []
    for case in cases:
        # Cases with variants show their first variant; glass shows its
        # illum window as it is (both programs take it as a secondary source).
        variant = 0 if case in ca.VARIANTS and case != "glass" else None
        folder, files = ca.case_files(case, variant)
        view = rif_view(case)
        size = ["-x", str(a.size), "-y", str(a.size)]
        tpm = ca.WORK / f"{case}.tpm"
        t0 = time.time()
        ca.run(ca.nice([exe, "mkpmap", "-fo+", "-apt", str(tpm), a.photons, ca.CASES[case][2], *files]), folder, env)
        t_map = time.time() - t0
        ours = ca.WORK / f"{case}-slowlight.hdr"
        t0 = time.time()
        with open(ours, "w") as f:
            subprocess.run(ca.nice([exe, "rpict", "-ap", str(tpm), str(a.n), "--shadow-samples", "16", *view, *size, *files]),
                           cwd=folder, env=env, stdout=f, check=True, stderr=subprocess.DEVNULL)
        t_ours = time.time() - t0
        opts = ["@render.opt"] if (folder / "render.opt").exists() else ["-u+"]
        key = re.sub(r"[^A-Za-z0-9.-]+", "_", " ".join(view))[:80]
        theirs = ca.WORK / f"{case}{ca.tag(variant)}-radiance-{a.size}-{key}.hdr"
        t_theirs = None
        if not theirs.exists():
            oct_ = ca.octree(case, env, variant)
            t0 = time.time()
            part = theirs.with_suffix(".part")
            with open(part, "w") as f:
                subprocess.run(ca.nice(["rpict", *view, *size, *opts, *RAD_OPTS, str(oct_)]),
                               cwd=folder, env=env, stdout=f, check=True)
            part.replace(theirs)
            t_theirs = time.time() - t0
        exposure = median_exposure(theirs, env)
        notes = [f"exposure {exposure} stops (both); slowlight: {a.photons} photons, N = {a.n}, --shadow-samples 16",
                 f"Radiance: {' '.join(opts + RAD_OPTS)}"]
        out = OUT / f"{case}.jpg"
        side_by_side(ca.VARIANTS[case][0][0] if variant is not None else case, to_ppm(ours, exposure, env), to_ppm(theirs, exposure, env), notes, out)
        rows.append((case, t_map, t_ours, t_theirs))
        print(f"{case}: mkpmap {t_map:.0f} s, slowlight rpict {t_ours:.1f} s, "
              f"Radiance rpict {'cached' if t_theirs is None else f'{t_theirs:.0f} s'} -> {out}", file=sys.stderr)
    print("| case | picture | mkpmap s | slowlight rpict s | Radiance rpict s |")
    print("|---|---|---|---|---|")
    for case, t_map, t_ours, t_theirs in rows:
        print(f"| {case} | ![{case}](corpus-pictures/{case}.jpg) | {t_map:.0f} | {t_ours:.1f} | "
              f"{'(cached)' if t_theirs is None else f'{t_theirs:.0f}'} |")


if __name__ == "__main__":
    main()
