#!/usr/bin/env python3
"""Compare slowlight's native gensky/gendaylit with Radiance's programs.

Runs `slowlight gensky ARGS` / `slowlight gendaylit ARGS` and Radiance's
`gensky` / `gendaylit` (by default the binaries shipped in the pyradiance
wheel: `pip install pyradiance==1.3.1`) for a list of argument sets and prints
one row per case: the largest relative difference over all numbers in the
output (relative to the larger of |Radiance value| and the resolution it was
printed with), and whether the words and line structure agree.

Usage: scripts/compare_gensky.py [--slowlight PATH] [--radiance-bin DIR] [-v]
Exit status 1 if any case differs by more than 1% or structurally.
Not part of the test suite (needs Radiance binaries).
"""
import argparse
import os
import shutil
import subprocess
import sys

GENSKY_CASES = [
    "3 21 12 -c -a 40 -o 105 -m 105",
    "6 21 10:30 +s",
    "6 21 12 -s",
    "12 1 +14.5 +i -a -33.9 -o -151.2 -m -150",
    "9 15 9 -i -a 52.5 -o -13.4 -m -15",
    "1 10 16 +s -a 64.1 -o 21.9 -m 15 -t 5",
    "7 4 12PDT +s -a 47.6 -o 122.3",
    "12 21 20 +s",
    "6 21 12 -u -B 150",
    "6 21 12 +s -b 22 -r 6e6 -g 0.35",
    "6 21 12 +i -R 700",
    "6 21 12 +s -a 20",
    "6 21 12 +s -y 2020",
    "2 29 8:15 -c -y 2024 -a 35.7 -o -139.7 -m -135",
    "-ang 45 30 -s",
    "-ang 10 -120 +i -g 0.1",
    "-ang 60 0 -c",
    "-ang -5 0 +s",
    "6 21 12 +s -a 23.4 -o 120",
    "6 21 12 -c -a 23.4 -o 120",
    "6 21 13:45edt +i -a 40.7 -o 74",
    "12 21 12 +s -a 80",
    "-ang 89 0 +s",
]

GENDAYLIT_CASES = [
    "6 21 12 -W 800 120",
    "6 21 12 -G 600 100 -O 1 -s",
    "6 21 12 -L 80000 20000 -O 2 -y 2021",
    "3 21 9 -W 300 200 -a 40 -o 105 -m 105",
    "12 1 14 -W 50 180 -a -33.9 -o -151.2 -m -150",
    "9 15 15 -P 2.5 0.25",
    "9 15 15 -P 1.0 0.1",
    "9 15 15 -P 12 0.3",
    "1 10 11 -E 300 -a 52.5 -o -13.4 -m -15",
    "6 21 12 -W 800 120 -d 15",
    "6 21 5 -W 20 30 -i 60",
    "12 21 20 -W 0 0",
    "-ang 30 20 -W 500 150",
    "-ang 55 -40 -W 700 90 -O 1 -g 0.3",
    "4 2 13 -W 0 250",
    "6 21 12 -W 800 120 -a 23.4 -o 120",
    "6 21 12 -W 800 120 -a 23.4 -o 120 -c",
    "6 21 23 -W 100 50 -a 80 -o 0 -m 0",
    "6 21 12 -L 130000 20000",
    "6 21 12 -E 1200",
    "6 21 19.9 -W 50 40 -i 60",
    "3 21 +12 -P 1.1 0.15 -s",
    "-ang -3 90 -W 0 10",
    "-ang 40 0 -W 1500 100",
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
    exe = shutil.which("gensky")
    if exe:
        return os.path.dirname(exe)
    sys.exit("no Radiance found: pip install pyradiance==1.3.1 or pass --radiance-bin")


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr.strip()


def resolution(tok):
    """Smallest step the token was printed with, e.g. '3.285e+01' -> 0.01."""
    mant, _, exp = tok.lower().partition("e")
    dec = len(mant.split(".")[1]) if "." in mant else 0
    return 10.0 ** (-dec) * 10.0 ** (int(exp) if exp else 0)


def compare(ours, theirs):
    """(max relative difference, first structural problem or '')."""
    a = ours.splitlines()[1:]  # skip the '# program args' echo
    b = theirs.splitlines()[1:]
    if len(a) != len(b):
        return float("nan"), f"{len(a)} lines vs Radiance's {len(b)}"
    worst = 0.0
    for n, (la, lb) in enumerate(zip(a, b), 2):
        ta, tb = la.split(), lb.split()
        if len(ta) != len(tb):
            return float("nan"), f"line {n}: '{la}' vs '{lb}'"
        for x, y in zip(ta, tb):
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                if x != y:
                    return float("nan"), f"line {n}: '{x}' vs '{y}'"
                continue
            worst = max(worst, abs(fx - fy) / max(abs(fy), resolution(y)))
    return worst, ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--slowlight", default=os.path.join(here, "..", "target", "release", "slowlight"))
    ap.add_argument("--radiance-bin", default=None)
    ap.add_argument("-v", "--verbose", action="store_true", help="print both outputs of differing cases")
    opt = ap.parse_args()
    rbin = find_radiance(opt.radiance_bin)
    env_lib = os.path.join(os.path.dirname(rbin), "lib")
    os.environ.setdefault("RAYPATH", ".:" + env_lib)

    failed = 0
    print(f"{'program':<10} {'max rel diff':>12}  {'status':<8} arguments")
    for prog, cases in (("gensky", GENSKY_CASES), ("gendaylit", GENDAYLIT_CASES)):
        for case in cases:
            args = case.split()
            rc1, ours, err1 = run([opt.slowlight, prog] + args)
            rc2, theirs, err2 = run([os.path.join(rbin, prog)] + args)
            if rc1 != 0 or rc2 != 0:
                status = "OK" if (rc1 != 0) == (rc2 != 0) else "EXIT"
                worst, why = float("nan"), f"exit {rc1} vs {rc2}: {err1 or err2}"
            else:
                worst, why = compare(ours, theirs)
                status = "OK" if not why and worst <= 0.01 else ("DIFF" if not why else "STRUCT")
            failed += status not in ("OK",)
            print(f"{prog:<10} {worst:>12.2e}  {status:<8} {case}" + (f"   [{why}]" if why else ""))
            if opt.verbose and status != "OK":
                print("--- slowlight\n" + ours + "--- Radiance\n" + theirs)
    print(f"{failed} case(s) differ")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
