#!/usr/bin/env python3
"""Radiance's own evaluation of the BSDF test files in tests/data/bsdf, as
recorded in tests/data/bsdf/radiance_values.txt (read by the tests of
src/shading/bsdf). Needs pyradiance (Radiance 6.0a's bsdf.c through
pyradiance.bsdf: SDevalBSDF, SDdirectHemi).

The generated files were made first, from tests/data/bsdf with RAYPATH=.:
  bsdf2klems -p -q -n 64 +forward +backward -f aniso.cal f > klems_quarter.xml
  bsdf2klems -p -h -n 16 +forward +backward -f aniso.cal f > klems_half.xml
  bsdf2ttree -p -t4 -g 3 +forward +backward -f aniso.cal f > tt4.xml
  bsdf2ttree -p -t3 -g 4 +forward +backward -f iso.cal g > tt3.xml

Directions are (theta, phi) in degrees in the BSDF's frame (z the normal,
y up), pointing away from the surface (theta > 90: the back).

Run with --check to compare a fresh evaluation with the recorded file
(the recorded values are what the Rust tests compare against).

Lines:
  lamb FILE rLambFront rLambBack tLambFront tLambBack        (CIE Y)
  eval FILE ti pi to po v0 v1 v2                             (1/sr)
  hemi FILE ti pi spec_r spec_t all                          (SDdirectHemi)
"""
import os
import random
import sys

import pyradiance.bsdf as b

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "bsdf")
FILES = ["sawtooth.xml", "testBSDF.xml", "klems_quarter.xml", "klems_half.xml", "tt3.xml", "tt4.xml"]


def main(out):
    rnd = random.Random(20261216)
    lines = [l.rstrip() for l in __doc__.splitlines()]
    lines = ["# " + l for l in lines]
    for f in FILES:
        sd = b.load_file(os.path.join(HERE, f))
        lamb = [sd.rLambFront.cie_y, sd.rLambBack.cie_y, sd.tLambFront.cie_y, sd.tLambBack.cie_y]
        lines.append("lamb %s %s" % (f, " ".join("%.7g" % v for v in lamb)))
        for k in range(48):
            # Every pairing of sides, twelve each.
            fi, fo = (k % 4) in (0, 1), (k % 4) in (0, 2)
            ti = rnd.uniform(1, 88)
            to = rnd.uniform(1, 88)
            ti, to = (ti if fi else 180 - ti), (to if fo else 180 - to)
            pi, po = rnd.uniform(0, 360), rnd.uniform(0, 360)
            v = b.query(sd, ti, pi, to, po)
            lines.append("eval %s %.6f %.6f %.6f %.6f %s" % (f, ti, pi, to, po, " ".join("%.7g" % x for x in v)))
        for k in range(16):
            ti = rnd.uniform(1, 88)
            ti = ti if k % 2 == 0 else 180 - ti
            pi = rnd.uniform(0, 360)
            h = [b.direct_hemi(sd, ti, pi, fl) for fl in (b.SAMPLE_R | b.SAMPLE_SP, b.SAMPLE_T | b.SAMPLE_SP, b.SAMPLE_ALL)]
            lines.append("hemi %s %.6f %.6f %s" % (f, ti, pi, " ".join("%.7g" % x for x in h)))
    with open(out, "w") as fp:
        fp.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    recorded = os.path.join(HERE, "radiance_values.txt")
    if sys.argv[1:] == ["--check"]:
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            fresh = os.path.join(d, "fresh.txt")
            main(fresh)
            data = lambda f: [l for l in open(f) if not l.startswith("#")]
            same = data(fresh) == data(recorded)
        print("recorded values reproduced" if same else "recorded values differ from this Radiance")
        sys.exit(0 if same else 1)
    main(sys.argv[1] if len(sys.argv) > 1 else recorded)
