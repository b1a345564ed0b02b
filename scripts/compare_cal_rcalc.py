#!/usr/bin/env python3
"""Records Radiance's rcalc on generated expressions and on the functions of
pyradiance's library .cal files, for tests/scene_cal_rcalc (in src/scene/cal/tests.rs).

Usage: scripts/compare_cal_rcalc.py [--rcalc PATH] [--lib DIR] [--n 600]

Writes tests/data/cal/rcalc_exprs.txt (generated expressions), and
tests/data/cal/rcalc_lib.txt plus copies of the .cal files it uses in
tests/data/cal/lib/ (Radiance's LBNL BSD-style licence). rcalc's values are
read as binary doubles (-od), written with 17 significant digits. A library
definition is kept when rcalc evaluates it at every input record; the others
(needing ray variables, arguments that are functions, or failing) are listed
as skipped with rcalc's message. Then runs `slowlight calc` over the same
inputs and prints how many values differ by more than 1e-12 relative.
"""
import argparse, os, random, re, shutil, struct, subprocess, sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PYRAD = "/root/.pyenv/versions/3.11.7/lib/python3.11/site-packages/pyradiance"
INPUTS = [
    [0.3, 0.7, 1.25],
    [-1.5, 2.0, 0.5],
    [4.0, -0.25, 3.0],
    [0.0, 1.0, -2.0],
    [10.5, 0.01, 0.9],
    [-0.8, -3.3, 7.0],
]

F1 = ["sin", "cos", "tan", "atan", "exp", "floor", "ceil", "sqrt", "log", "log10", "asin", "acos", "rand"]


SAFE_F1 = ["sin", "cos", "atan", "floor", "ceil", "rand"]


def gen(r, depth, params, safe=False):
    """A random expression; `params` are names usable as values. `safe`
    expressions cannot be NaN: min and max get only those, since rcalc
    6.0a's result with a NaN argument depends on its position (not emulated)."""
    leaves = ["$1", "$2", "$3"] + params + ["a", "b", "PI"]
    if depth <= 0 or r.random() < 0.2:
        c = r.random()
        if c < 0.45:
            return r.choice(leaves)
        if c < 0.7:
            return r.choice(["2", "0.5", "3", "1e-1", ".25", "1.5e+1", "7.", "10"])
        return "%g" % round(r.uniform(-5, 5), 3)
    k = r.random()
    d = depth - 1
    if safe:
        if k < 0.5:
            return gen(r, d, params, True) + r.choice(["+", "-", "*"]) + gen(r, d, params, True)
        return r.choice(SAFE_F1) + "(" + gen(r, d, params, True) + ")"
    if k < 0.35:
        op = r.choice(["+", "-", "*", "/", "^", "+", "-", "*"])
        sp = r.choice(["", " "])
        return gen(r, d, params) + sp + op + sp + gen(r, d, params)
    if k < 0.45:
        e = gen(r, d, params)
        return "-" + e if e[0] not in "+-" else "-(" + e + ")"
    if k < 0.55:
        return "(" + gen(r, d, params) + ")"
    if k < 0.7:
        return r.choice(F1) + "(" + gen(r, d, params) + ")"
    if k < 0.76:
        return "if(%s, %s, %s)" % (gen(r, d, params), gen(r, d, params), gen(r, d, params))
    if k < 0.82:
        n = r.randint(1, 4)
        return "%s(%s)" % (r.choice(["min", "max"]), ",".join(gen(r, d, params, True) for _ in range(n)))
    if k < 0.86:
        return "select(%s,%s)" % (r.choice(["0", "1", "2", "3", "$1", "1.6", "-0.2"]), ",".join(gen(r, d, params) for _ in range(3)))
    if k < 0.9:
        return "atan2(%s, %s)" % (gen(r, d, params), gen(r, d, params))
    if k < 0.95:
        return "f(%s,%s)" % (gen(r, d, params), gen(r, d, params))
    return "g(%s,%s)" % (r.choice(["h", "sin", "sqrt"]), gen(r, d, params))


DEFS = "a = $1*2 - $3; b : 3.5; f(x,y) = x*y - a; h(u) = u^2 + 1; g(fn, v) = fn(v) + fn(v+1);"


def run_rcalc(rcalc, args, inputs, nout, env):
    text = "".join(" ".join(repr(x) for x in rec) + "\n" for rec in inputs)
    p = subprocess.run([rcalc, "-od"] + args, input=text.encode(), capture_output=True, env=env, timeout=60)
    if p.returncode != 0 or len(p.stdout) != 8 * nout * len(inputs):
        return None, p.stderr.decode(errors="replace").strip()
    vals = struct.unpack("%dd" % (nout * len(inputs)), p.stdout)
    return [vals[i * nout:(i + 1) * nout] for i in range(len(inputs))], p.stderr.decode(errors="replace").strip()


def fmt(v):
    return repr(float(v)) if v == v else "nan"


def defs_of(text):
    """Top-level definitions of a .cal file: (name, nparams or None)."""
    body = re.sub(r"\{[^{}]*\}", " ", text)
    body = re.sub(r"\{[^{}]*\}", " ", body)
    out = []
    for stmt in body.split(";"):
        m = re.match(r"\s*([A-Za-z][A-Za-z0-9_.]*)\s*(\(([^)]*)\))?\s*[=:]", stmt)
        if m and "`" not in m.group(1):
            out.append((m.group(1), None if m.group(2) is None else len(m.group(3).split(","))))
    seen, uniq = set(), []
    for d in out:
        if d[0] not in seen:
            seen.add(d[0])
            uniq.append(d)
    return uniq


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rcalc", default=os.path.join(PYRAD, "bin", "rcalc"))
    ap.add_argument("--lib", default=os.path.join(PYRAD, "lib"))
    ap.add_argument("--n", type=int, default=600)
    ap.add_argument("--seed", type=int, default=14)
    a = ap.parse_args()
    env = dict(os.environ, RAYPATH=".:" + a.lib)
    out_dir = os.path.join(ROOT, "tests", "data", "cal")
    os.makedirs(os.path.join(out_dir, "lib"), exist_ok=True)
    inputs_line = "I " + " | ".join(" ".join(repr(x) for x in rec) for rec in INPUTS)

    # 1. Generated expressions: one rcalc run for all of them.
    r = random.Random(a.seed)
    exprs, failing = [], []
    while len(exprs) < a.n:
        e = gen(r, r.randint(1, 5), [])
        v, err = run_rcalc(a.rcalc, ["-e", DEFS, "-e", "$1=" + e], INPUTS, 1, env)
        if v is None:
            failing.append((e, err.splitlines()[-1].strip() if err else "no output"))
        else:
            exprs.append(e)
    chans = ";".join("$%d=%s" % (i + 1, e) for i, e in enumerate(exprs))
    vals, err = run_rcalc(a.rcalc, ["-e", DEFS, "-e", chans], INPUTS, len(exprs), env)
    if vals is None:
        sys.exit("rcalc failed on the generated expressions: " + err)
    with open(os.path.join(out_dir, "rcalc_exprs.txt"), "w") as f:
        f.write("# rcalc 6.0a (pyradiance 1.3.1) on generated expressions; written by\n")
        f.write("# scripts/compare_cal_rcalc.py --n %d --seed %d: rcalc -od -e DEFS -e '$1=E1;$2=E2;...'\n" % (a.n, a.seed))
        f.write("# D: definitions; I: input records ($1 $2 $3); E: expression; V: rcalc's value per record\n")
        f.write("D " + DEFS + "\n" + inputs_line + "\n")
        for i, e in enumerate(exprs):
            f.write("E " + e + "\nV " + " ".join(fmt(v[i]) for v in vals) + "\n")
        f.write("# X: expressions rcalc refuses (its message after ':')\n")
        for e, why in failing:
            f.write("X %s : %s\n" % (e, why))
    print("expressions: %d (and %d refused), rcalc warnings: %d lines" % (len(exprs), len(failing), len(err.splitlines())))

    # 2. Library files: each definition alone first, to know what rcalc can evaluate.
    kept, skipped = [], []
    for fn in sorted(os.listdir(a.lib)):
        if not fn.endswith(".cal"):
            continue
        text = open(os.path.join(a.lib, fn), errors="replace").read()
        good = []
        for name, np in defs_of(text):
            call = name if np is None else "%s(%s)" % (name, ",".join("$%d" % (k % 3 + 1) for k in range(np)))
            v, err = run_rcalc(a.rcalc, ["-f", fn, "-e", "$1=" + call], INPUTS, 1, env)
            if v is None:
                skipped.append((fn, call, err.splitlines()[-1] if err else "no output"))
            else:
                good.append(call)
        if good:
            good = good[:12]
            chans = ";".join("$%d=%s" % (i + 1, c) for i, c in enumerate(good))
            v, err = run_rcalc(a.rcalc, ["-f", fn, "-e", chans], INPUTS, len(good), env)
            if v is None:
                skipped.append((fn, "all together", err))
                continue
            shutil.copy(os.path.join(a.lib, fn), os.path.join(out_dir, "lib", fn))
            kept.append((fn, good, v))
    with open(os.path.join(out_dir, "rcalc_lib.txt"), "w") as f:
        f.write("# rcalc 6.0a (pyradiance 1.3.1) on definitions of pyradiance's lib/*.cal (copies in lib/);\n")
        f.write("# written by scripts/compare_cal_rcalc.py: RAYPATH=.:lib rcalc -od -f FILE -e '$1=CALL;...'\n")
        f.write("# F: file; E: call; V: rcalc's value per input record; S: skipped (rcalc's message)\n")
        f.write(inputs_line + "\n")
        for fn, good, v in kept:
            f.write("F " + fn + "\n")
            for i, c in enumerate(good):
                f.write("E " + c + "\nV " + " ".join(fmt(rec[i]) for rec in v) + "\n")
        for fn, call, why in skipped:
            f.write("S %s %s : %s\n" % (fn, call, why.replace("\n", " ")))
    print("library: %d files, %d calls kept, %d skipped" % (len(kept), sum(len(k[1]) for k in kept), len(skipped)))

    # 3. Live comparison with slowlight calc.
    sl = os.path.join(ROOT, "target", "release", "slowlight")
    if os.path.exists(sl):
        chans = ";".join("$%d=%s" % (i + 1, e) for i, e in enumerate(exprs))
        text = "".join(" ".join(repr(x) for x in rec) + "\n" for rec in INPUTS)
        p = subprocess.run([sl, "calc", "-od", "-e", DEFS, "-e", chans], input=text.encode(), capture_output=True, env=env)
        got = struct.unpack("%dd" % (len(p.stdout) // 8), p.stdout)
        want = [x for rec in vals for x in rec]
        bad = sum(1 for g, w in zip(got, want) if not same(g, w))
        print("slowlight calc vs rcalc: %d of %d values differ (>1e-12 relative)%s" % (bad, len(want), "" if len(got) == len(want) else " (count differs: %s)" % p.stderr.decode()))


def same(g, w):
    if g != g or w != w:
        return g != g and w != w
    if g == w:
        return True
    return abs(g - w) <= 1e-12 * max(abs(g), abs(w))


if __name__ == "__main__":
    main()
