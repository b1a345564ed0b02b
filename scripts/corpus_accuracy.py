#!/usr/bin/env python3
"""Steady irradiance of slowlight against converged Radiance on the corpus.

For each Radiance test-suite scene (and the office) of
/work/shared/radiance-tests that slowlight loads without --allow-shell,
compares slowlight's steady irradiance at points on diffuse surfaces
(scripts/data/corpus/CASE.pts) with Radiance 6.0a's rtrace, run as that
corpus's README says. Not part of the test suite; results in
docs/corpus-accuracy.md.

    python3 scripts/corpus_accuracy.py                  # every case, table on stdout
    python3 scripts/corpus_accuracy.py glass office     # some cases
    python3 scripts/corpus_accuracy.py --make-points    # regenerate the point files

Points (--make-points): a 24 x 24 grid of rays of the case's fisheye view
(fish.vf, the office's fish.vp) traced by Radiance's rtrace (-opNM: hit,
unperturbed normal, material); hits whose material is plastic, plastic2 or
trans with a diffuse reflectance (mean colour x (1 - spec) [x (1 - trans)])
of at least 0.05 are kept; a cheap irradiance (-ab 2 -ad 256) drops those
below 2 % of the brightest; 16 are taken evenly along the list. Each point
is lifted 1 mm (scene units: 1e-3, office 0.0131 = 1 mm) along the normal
turned towards the eye.

Besides the cases as given: variants with some files replaced, for the
reference only or for both programs (VARIANTS: glass's illum window as its
glass, spectra without its smooth metals, tfunc's sky as light panels), and
the daylit cases with photon
ports on their window (PORTS). References are cached in CORPUS_WORK
(default /tmp/corpus-accuracy) by the points' text.
"""
import argparse
import hashlib
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CORPUS = Path(os.environ.get("CORPUS", "/work/shared/radiance-tests"))
DATA = REPO / "scripts" / "data" / "corpus"
WORK = Path(os.environ.get("CORPUS_WORK", "/tmp/corpus-accuracy"))

C_M = "299792458"
# case: (folder, view file, speed of light in scene units/s, point offset)
CASES = {
    **{c: ("renders", "fish.vf", C_M, 1e-3) for c in
       ["dielectric", "glass", "inst", "mesh", "mirror", "patterns", "spectra", "tfunc", "trans",
        "prism1", "prism2", "trans2", "wgmdf"]},
    "office": ("office", "fish.vp", "3934284226", 1e-3 / 0.0762),
}
# Cases whose Radiance reference also runs on changed files: case -> list
# of (row name, {file replaced: replacement in DATA}, whether slowlight reads
# the replacements too or only the reference does[, {reference option: value}
# replacing REF_OPTS's]). glass's window is an illum made by mkillum (from
# the original sunset.hdr, not the stand-in sky): both programs take its
# recorded distribution as the window's light. Its variant is the same
# window as plain glass (named illum_mat, for the ports row), read by both.
VARIANTS = {"glass": [("glass, illum as its glass", {"glass_ill.rad": "glass_noillum.rad"}, True)],
            # spectra's smooth metals (vases, cylinder) focus the luminaire onto the
            # ceiling points; Radiance's reference cannot see that light.
            "spectra": [("spectra, no smooth metals", {"spectral_objs.rad": "spectral_objs_nometal.rad"}, True)],
            # prism.cal's redirections shrink the sun's image (by 1/1.486, 1/1.191);
            # Radiance's -dj 0 shadow rays to the virtual suns' centres count
            # its whole solid angle. The replacements scale only those rays.
            "prism1": [("prism1, relayed sun by the rule", {"prism1.rad": "prism1_rule.rad"}, False)],
            "prism2": [("prism2, relayed sun by the rule", {"prism2.rad": "prism2_rule.rad"}, False)],
            # rtrace passes light that is not from a light source through
            # tfunc's transfunc window diffusely, slowlight by the function: the
            # sky as light panels, which rtrace evaluates the function towards;
            # and the same with a rougher lobe, which rtrace's ambient rays converge on.
            # The reference of these jitters its source samples (-dj 1): with
            # -dj 0 rtrace takes each panel at one point from the window's
            # ambient hits, where the function is far from constant over it.
            "tfunc": [("tfunc, sky as light panels", {"sunset_sky.rad": "tfunc_panels.rad"}, True, {"-dj": "1"}),
                      ("tfunc, sky as light panels, rough lobe",
                       {"sunset_sky.rad": "tfunc_panels.rad", "illum_tfunc.rad": "illum_tfunc_rough.rad"}, True, {"-dj": "1"})]}

# Cases that slowlight refuses today; checked again on every run.
REFUSED = ["mixtex"]
# Photon ports for the daylit cases (mkpmap -apo MOD on the window's
# modifier): an extra row each, against the same reference. mirror: the glass pane inside its end wall, larger than the opening the antimatter cuts.
PORTS = {"dielectric": "dielectric_pink", "glass": "illum_mat", "mirror": "glass_blue", "tfunc": "tfunc_mat", "trans": "yellow_trans",
         "office": "window_glass", "prism1": "prism1mat", "prism2": "prism2mat", "trans2": "trans2_mat"}
# Cases whose reference takes no penumbra term (see jitter_correction):
# inst's glows of positive radius light only points within it of the
# *sampled* point (source.c), so -dj 1 moves that test (point 14, 1.52 from
# the centre of a bulb of radius 1.5: +22 %) where slowlight, like -dj 0,
# tests the centre. The prisms' rule variants (in main) already correct the
# -dj 0 virtual suns (coef/J on those rays); jittered rays would do it twice.
NO_JITTER = {"inst"}
REF_OPTS = "-ab 10 -lr -12 -aa 0 -as 0 -lw 1e-6 -dj 0 -ds 0.05 -ad 4096".split()
DIFFUSE = {"plastic", "plastic2", "trans"}


def radiance_env():
    import pyradiance
    root = os.path.dirname(pyradiance.__file__)
    env = dict(os.environ)
    env["PATH"] = os.path.join(root, "bin") + os.pathsep + env["PATH"]
    env["RAYPATH"] = ".:../lib:" + os.path.join(root, "lib")
    return env


def run(cmd, cwd, env, inp=None):
    p = subprocess.run(cmd, cwd=cwd, env=env, input=inp, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))}: exit {p.returncode}\n{p.stderr[-2000:]}")
    return p.stdout


def nice(cmd):
    return ["nice", "-n", "10", *cmd]


def case_files(case, variant=None):
    """The case's folder and files, with variant `variant`'s replacements (an index of VARIANTS[case])."""
    folder = CORPUS / CASES.get(case, ("renders",))[0]
    files = (folder / f"{case}.files").read_text().split()
    if variant is not None:
        repl = VARIANTS[case][variant][1]
        files = [str(DATA / repl[f]) if f in repl else f for f in files]
    return folder, files


def tag(variant):
    """File name suffix of a variant (None: the case as given)."""
    return "" if variant is None else "-variant" if variant == 0 else f"-variant{variant}"


def tokens(path):
    """Tokens of a Radiance scene file, comments and ! lines dropped; the
    files a ! line names are returned apart."""
    toks, incl = [], []
    for line in path.read_text(errors="replace").splitlines():
        s = line.strip()
        if s.startswith("!"):
            incl += [w for w in s[1:].split() if (path.parent / w).is_file()]
            continue
        toks += s.split("#", 1)[0].split()
    return toks, incl


def material_types(folder, files):
    """name -> (type, real args) for every primitive of the files and the
    files their ! commands name."""
    out, seen, todo = {}, set(), list(files)
    while todo:
        f = folder / todo.pop()
        if f in seen or not f.is_file() or f.suffix in (".oct", ".octf", ".rtm", ".hdr", ".pic", ".dat", ".cal"):
            continue
        seen.add(f)
        toks, incl = tokens(f)
        todo += incl
        i = 0
        try:
            while i + 3 < len(toks):
                _mod, typ, name = toks[i:i + 3]
                i += 3
                ns = int(toks[i]); i += 1 + ns
                ni = int(toks[i]); i += 1 + ni
                nr = int(toks[i]); reals = [float(x) for x in toks[i + 1:i + 1 + nr]]; i += 1 + nr
                out[name] = (typ, reals)
        except (ValueError, IndexError):
            pass  # not a plain scene file (a mesh or a view): what was read stands
    return out


def diffuse_reflectance(typ, r):
    if typ in ("plastic", "trans") and len(r) >= 5:
        d = sum(r[:3]) / 3 * (1 - r[3])
        return d * (1 - r[5]) if typ == "trans" and len(r) >= 7 else d
    if typ == "plastic2" and len(r) >= 6:
        return sum(r[:3]) / 3 * (1 - r[3])
    return 0.0


def make_points(case, env, n_pts=16):
    folder, files = case_files(case)
    view, offset = CASES[case][1], CASES[case][3]
    oct_ = octree(case, env)
    rays = run(["vwrays", "-fa", "-x", "24", "-y", "24", "-vf", view], folder, env)
    rays = [l for l in rays.splitlines() if l.strip() and any(float(x) != 0 for x in l.split()[3:6])]
    hits = run(["rtrace", "-h", "-fa", "-opNM", str(oct_)], folder, env, "\n".join(rays) + "\n")
    mats = material_types(folder, files)
    cand = []
    for ray, h in zip(rays, hits.splitlines()):
        w = h.split()
        if len(w) < 7:
            continue
        typ, reals = mats.get(w[6], ("?", []))
        if typ not in DIFFUSE or diffuse_reflectance(typ, reals) < 0.05:
            continue
        p = [float(x) for x in w[:3]]
        n = [float(x) for x in w[3:6]]
        d = [float(x) for x in ray.split()[3:6]]
        if sum(a * b for a, b in zip(n, d)) > 0:
            n = [-x for x in n]
        cand.append(([p[k] + offset * n[k] for k in range(3)], n, w[6]))
    pts = "".join(f"{p[0]:.6g} {p[1]:.6g} {p[2]:.6g} {n[0]:.6g} {n[1]:.6g} {n[2]:.6g}\n" for p, n, _ in cand)
    quick = run(nice(["rtrace", "-h", "-I", "-ab", "2", "-ad", "256", "-aa", "0", "-lw", "1e-4", str(oct_)]), folder, env, pts)
    e = [sum(map(float, l.split()[:3])) / 3 for l in quick.splitlines()]
    lit = [c for c, v in zip(cand, e) if v >= 0.02 * max(e)]
    step = max(1, len(lit) / n_pts)
    chosen = [lit[int(k * step)] for k in range(min(n_pts, len(lit)))]
    DATA.mkdir(parents=True, exist_ok=True)
    with open(DATA / f"{case}.pts", "w") as f:
        f.write(f"# {case}: {len(chosen)} points on diffuse surfaces (x y z nx ny nz; material in the comment),\n"
                f"# made by scripts/corpus_accuracy.py --make-points from a 24x24 grid of {view}\n")
        for p, n, m in chosen:
            f.write(f"{p[0]:.6g} {p[1]:.6g} {p[2]:.6g} {n[0]:.6g} {n[1]:.6g} {n[2]:.6g} # {m}\n")
    print(f"{case}: {len(cand)} diffuse hits, {len(lit)} lit, {len(chosen)} points", file=sys.stderr)


def octree(case, env, variant=None):
    folder, files = case_files(case, variant)
    WORK.mkdir(parents=True, exist_ok=True)
    oct_ = WORK / f"{case}{tag(variant)}.oct"
    stale = oct_.exists() and any((folder / f).stat().st_mtime > oct_.stat().st_mtime for f in files)
    if not oct_.exists() or stale:
        with open(oct_, "w") as f:
            subprocess.run(["oconv", "-f", *files], cwd=folder, env=env, stdout=f, check=True)
    return oct_


def read_points(case):
    return "".join(l.split("#")[0].strip() + "\n" for l in (DATA / f"{case}.pts").read_text().splitlines()
                   if l.split("#")[0].strip())


def values(text):
    return [sum(map(float, l.split()[:3])) / 3 for l in text.splitlines() if l.strip()]


def ref_setup(case, env, variant, kind):
    """The case's folder, octree, points, Radiance options (the case's, and
    REF_OPTS with a variant's replacements) and the cache file for a
    reference `kind`, keyed by the points' text and a variant's files and options."""
    folder, _ = case_files(case)
    oct_, pts = octree(case, env, variant), read_points(case)
    # A variant's replacement files are part of the key: editing one makes a new reference.
    key = pts + ("".join((DATA / n).read_text() for n in VARIANTS[case][variant][1].values()) if variant is not None else "")
    ref_opts = list(REF_OPTS)
    for o, v in (VARIANTS[case][variant][3] if variant is not None and len(VARIANTS[case][variant]) > 3 else {}).items():
        ref_opts[ref_opts.index(o) + 1] = v
        key += f" {o} {v}"
    h = hashlib.sha1(key.encode()).hexdigest()[:12]
    # The office has no render.opt: its rif sets no rendering options.
    opts = ["@render.opt"] if (folder / "render.opt").exists() else ["-u+"]
    return folder, oct_, pts, opts, ref_opts, WORK / f"{case}{tag(variant)}.{kind.split('-')[0]}-{h}-{kind.split('-')[1]}.json"


def reference(case, env, runs, variant=None):
    """Radiance's values, runs x points, and the time per run; cached in
    WORK by the points' text and a variant's files (the reference does not depend on slowlight)."""
    folder, oct_, pts, opts, ref_opts, cache = ref_setup(case, env, variant, f"ref-{runs}")
    if cache.exists():
        return json.loads(cache.read_text())
    out, t0 = [], time.time()
    for k in range(runs):
        if k:
            time.sleep(1.1)  # -u+ seeds from the clock
        out.append(values(run(nice(["rtrace", "-h", "-I", *ref_opts, *opts, str(oct_)]), folder, env, pts)))
    res = [out, (time.time() - t0) / runs]
    cache.write_text(json.dumps(res))
    return res


def jitter_correction(case, env, samples, variant=None):
    """Per point, Radiance's direct irradiance with its sources' areas sampled
    (-dj 1, the mean of `samples` jittered runs) minus the reference's
    (-dj 0: each source, or each -ds cell of one, by its centre only). The
    reference's direct term is exact except in a penumbra, where a
    centre-sampled sun is all or nothing; adding this makes it converged there
    too. Cached like the reference."""
    folder, oct_, pts, opts, ref_opts, cache = ref_setup(case, env, variant, f"dj-{samples}")
    if cache.exists():
        return json.loads(cache.read_text())
    base = list(ref_opts)
    if base[base.index("-dj") + 1] != "0":
        return [0.0] * len(pts.splitlines())  # a jittered reference (a variant's own -dj) needs none
    base[base.index("-ab") + 1] = "0"
    jit = list(base)
    jit[jit.index("-dj") + 1] = "1"
    d0 = values(run(nice(["rtrace", "-h", "-I", *base, *opts, str(oct_)]), folder, env, pts))
    n = len(d0)
    d1 = values(run(nice(["rtrace", "-h", "-I", *jit, *opts, "-u+", str(oct_)]), folder, env, pts * samples))
    res = [statistics.fmean(d1[k::n]) - d0[k] for k in range(n)]
    cache.write_text(json.dumps(res))
    return res


def refusals(env, exe):
    """The cases slowlight does not load, with its message."""
    out = []
    for c in REFUSED:
        folder, files = case_files(c)
        p = subprocess.run([exe, "check", *files], cwd=folder, env=env, capture_output=True, text=True)
        msg = (p.stderr.strip().splitlines() or ["?"])[-1]
        out.append((c, "loads now" if p.returncode == 0 else msg))
    return out


def slowlight(case, env, exe, photons, n, gathers, port=False, variant=None):
    if variant is not None and not VARIANTS[case][variant][2]:
        variant = None  # the reference's change only
    folder, files = case_files(case, variant)
    tpm = WORK / f"{case}{tag(variant)}{'-port' if port else ''}.tpm"
    pts = read_points(case)
    t0 = time.time()
    mk = [exe, "mkpmap", "-fo+", "-apt", str(tpm), photons, CASES[case][2]]
    try:
        run(nice([*mk, *(["-apo", PORTS[case]] if port else []), *files]), folder, env)
    except RuntimeError as e:
        if not (port and "normals must point" in str(e)):
            raise
        t0 = time.time()  # the port faces the other way
        run(nice([*mk, "-apo-", PORTS[case], *files]), folder, env)
    t_map = time.time() - t0
    res = {}
    for g in gathers:
        t0 = time.time()
        extra = [] if g is None else ["-ab", "0"]
        res[g] = (values(run(nice([exe, "rtrace", "-h", "-I", *extra, "-ap", str(tpm), str(n), *files]), folder, env, pts)),
                  time.time() - t0)
    return t_map, res


def pct(x):
    return f"{100 * x:.1f} %"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cases", nargs="*")
    ap.add_argument("--make-points", action="store_true")
    ap.add_argument("--runs", type=int, default=2, help="Radiance reference runs (default 2)")
    ap.add_argument("--photons", default="2m")
    ap.add_argument("-n", type=int, default=200)
    ap.add_argument("--no-ab0", action="store_true", help="skip the -ab 0 (no final gather) column")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--detail", action="store_true", help="per-point table too")
    ap.add_argument("--dj-samples", type=int, default=1000,
                    help="jittered direct samples per point for the penumbra correction (0: none, the "
                         "corpus README's reference as it is)")
    a = ap.parse_args()
    env = radiance_env()
    env_b = dict(env, CARGO_BUILD_JOBS=env.get("CARGO_BUILD_JOBS", "1"))
    if not a.no_build:
        subprocess.run(nice(["cargo", "build", "--release", "--quiet"]), cwd=REPO, env=env_b, check=True)
    exe = os.environ.get("SLOWLIGHT", str(REPO / "target" / "release" / "slowlight"))
    cases = a.cases or list(CASES)
    if a.make_points:
        for c in cases:
            make_points(c, env)
        return
    rows, detail = [], []
    jobs = [(c, None, False) for c in cases] + [(c, k, False) for c in cases for k in range(len(VARIANTS.get(c, [])))]
    # Ports rows: against the case as given, and against its first variant;
    # not against a reference only the variant makes meaningful (glass's illum).
    jobs += [(c, None, True) for c in cases if c in PORTS and not (c in VARIANTS and not VARIANTS[c][0][2])]
    jobs += [(c, 0, True) for c in cases if c in PORTS and c in VARIANTS]
    for c, variant, port in jobs:
        refs, t_ref = reference(c, env, a.runs, variant)
        mean = [statistics.fmean(v) for v in zip(*refs)]
        if a.dj_samples and not (c in NO_JITTER or (variant is not None and c in ("prism1", "prism2"))):
            mean = [m + d for m, d in zip(mean, jitter_correction(c, env, a.dj_samples, variant))]
        spread = [(max(v) - min(v)) / m if m > 0 else 0.0 for v, m in zip(zip(*refs), mean)]
        t_map, res = slowlight(c, env, exe, a.photons, a.n, [None] if a.no_ab0 else [None, 0], port, variant)
        name = (VARIANTS[c][variant][0] if variant is not None else c) + (f", -apo {PORTS[c]}" if port else "")
        row = [name, str(len(mean)), f"{t_ref:.0f} s", pct(statistics.median(spread)), pct(max(spread)), f"{t_map:.0f} s"]
        for g, (v, t) in res.items():
            err = [abs(s - r) / r for s, r in zip(v, mean)]
            row += [pct(statistics.median(err)), pct(max(err)), f"{t:.1f} s"]
            if g is None:
                ok = statistics.median(err) <= 0.10 and max(err) <= 0.25
        row.append("yes" if ok else "no")
        rows.append(row)
        for k, r in enumerate(mean):
            detail.append([name, str(k + 1), f"{r:.4g}", pct(spread[k])] +
                          [f"{100 * (res[g][0][k] - r) / r:+.1f} %" for g in res])
        print(" | ".join(row), file=sys.stderr, flush=True)
    head = ["case", "points", "Radiance time/run", "ref. spread median", "ref. spread max", "mkpmap time",
            "median err", "max err", "rtrace time"]
    if not a.no_ab0:
        head += ["median err -ab 0", "max err -ab 0", "rtrace -ab 0 time"]
    head.append("target met")
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print("\n| case | refusal |\n|---|---|")
    for c, msg in refusals(env, exe):
        print(f"| {c} | {msg} |")
    if a.detail:
        h = ["case", "point", "reference W/m2", "ref. spread", "slowlight"] + ([] if a.no_ab0 else ["slowlight -ab 0"])
        print("\n| " + " | ".join(h) + " |\n|" + "---|" * len(h))
        for r in detail:
            print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
