#!/usr/bin/env python3
"""Radiance references for texdata, mixdata, mixpict and mixtext.

Mixtures: a glow square in z = 0 (normal +z) modified by one mixture of two
colorfunc patterns (red and blue), or a mixture of two glow materials,
looked at straight down from z = 1 by `rtrace -h -ab 0 -ov`: the radiance
is the mixture's value at (x, y) = (Px, Py).

texdata: a plastic square lit by a distant source, textured by texdata,
recorded by `rtrace -h -ab 0 -ovn` (value, then the perturbed normal); the
same square without the texture is recorded as tex_plain.

Writes, per case NAME: NAME.rad, NAME.rays (origin, direction) and
NAME.out (rtrace's output), plus the data files and pictures the scenes
name. Run from this folder with Radiance 6.0a (pyradiance 1.3.1):

    PATH=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")/bin:$PATH \\
        RAYPATH=.:$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")/lib python3 make_refs.py

The commands per case: `oconv NAME.rad > NAME.oct` and
`rtrace -h -ab 0 -ov[n] NAME.oct < NAME.rays > NAME.out` (the .oct is
deleted). helvet.fnt is Radiance's (public domain, see its first line).
"""
import math
import os
import subprocess

SIDES = """void colorfunc red 4 1 .2 .1 .
0
0
void colorfunc blue 4 .1 .3 1 .
0
0
"""

GLOW = """{pat} glow g 0 0 4 1 1 1 0
g polygon sq 0 0 12 -20 -20 0 20 -20 0 20 20 0 -20 20 0
"""

MATS = """void glow g1 0 0 4 2 .5 0 0
void glow g2 0 0 4 0 .25 1 0
"""

SQUARE = """g polygon sq 0 0 12 -20 -20 0 20 -20 0 20 20 0 -20 20 0
"""


def write(name, text):
    with open(name, "w") as f:
        f.write(text)


def grid(x0, x1, nx, y0, y1, ny):
    return [(x0 + (x1 - x0) * i / (nx - 1), y0 + (y1 - y0) * j / (ny - 1))
            for j in range(ny) for i in range(nx)]


def run(name, scene, points, out="-ov"):
    write(name + ".rad", scene)
    write(name + ".rays", "".join(f"{x:.9g} {y:.9g} 1 0 0 -1\n" for x, y in points))
    with open(name + ".oct", "wb") as f:
        subprocess.run(["oconv", name + ".rad"], stdout=f, check=True)
    with open(name + ".rays") as fi, open(name + ".out", "w") as fo:
        subprocess.run(["rtrace", "-h", "-ab", "0", out, name + ".oct"], stdin=fi, stdout=fo, check=True)
    os.remove(name + ".oct")


def pattern_case(name, mixture, points):
    """A mixture of the two colorfuncs on the glow."""
    run(name, SIDES + mixture + GLOW.format(pat=mixture.split()[2]), points)


def material_case(name, mixture, points):
    """A mixture (named g) of the two glows."""
    run(name, MATS + mixture + SQUARE, points)


def rgbe(r, g, b):
    d = max(r, g, b)
    if d <= 1e-32:
        return bytes(4)
    m, e = math.frexp(d)
    s = m * 256.0 / d
    return bytes([int(r * s), int(g * s), int(b * s), e + 128])


def picture(name, xr, yr, pix):
    """A flat RGBE picture, -Y yr +X xr; pix(x, y) from the bottom left."""
    body = bytearray()
    for s in range(yr):
        for x in range(xr):
            body += rgbe(*pix(x, yr - 1 - s))
    with open(name, "wb") as fo:
        fo.write(f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {yr} +X {xr}\n".encode() + bytes(body))


def main():
    line = [(x / 8.0 - 1.0, 0.3) for x in range(33)]
    # mixdata: 1-D, values past 0 and 1 (clipped), through A1 * v.
    write("coef.dat", "1\n0 3 6\n0 0.25 1.5 -0.5 0.8 1\n")
    write("mix.cal", "sc(v) = A1 * v;\nlum(r, g, b) = .2 * r + .7 * g + .1 * b;\n")
    pattern_case("mixdata", "void mixdata m 6 red blue sc coef.dat mix.cal Px\n0\n1 0.9\n", line)
    material_case("mixdata_mat", "void mixdata g 6 g1 g2 noop coef.dat . Px\n0\n0\n", line)
    # mixpict: the luminance of a 4 x 3 picture, one side void.
    picture("coef.hdr", 4, 3, lambda x, y: (0.5 * x, 0.8 * y, 0.0))
    pattern_case("mixpict", "void mixpict m 7 red void lum coef.hdr mix.cal Px Py\n0\n0\n",
                 grid(-0.2, 1.5, 12, -0.2, 1.2, 9))
    material_case("mixpict_mat", "void mixpict g 7 g1 g2 lum coef.hdr mix.cal Px Py\n0\n0\n",
                  grid(-0.2, 1.5, 12, -0.2, 1.2, 9))
    # mixtext: red inside the glyphs, blue outside.
    text = "void mixtext m 6 red blue helvet.fnt . Mix it\n0\n9 -1 1 0 .5 0 0 0 -1 0\n"
    pattern_case("mixtext", text, grid(-1.0, 1.0, 41, -0.2, 1.2, 15))
    material_case("mixtext_mat", text.replace("mixtext m 6 red blue", "mixtext g 6 g1 g2"),
                  grid(-1.0, 1.0, 41, -0.2, 1.2, 15))
    # texdata: x and y perturbations from three 1-D files (the z file is
    # the x one), turned by -rz 90; a distant source off the normal.
    write("tx.dat", "1\n-1 1 5\n0 0.3 -0.2 0.5 0.1\n")
    write("ty.dat", "1\n-1 1 3\n0.2 -0.4 0.1\n")
    write("tex.cal", "px(a, b, c) = a;\npy(a, b, c) = A1 * b;\npz(a, b, c) = 0;\n")
    lit = ("void light sun 0 0 3 1e4 1e4 1e4\nsun source s 0 0 4 1 .5 2 1\n")
    tex = "void texdata t 10 px py pz tx.dat ty.dat tx.dat tex.cal Px -rz 90\n0\n1 0.5\n"
    plas = "{m} plastic g 0 0 5 .5 .5 .5 0 0\n" + SQUARE
    # Under -rz 90 the data run along world y.
    points = [(0.1, y / 8.0 - 1.25) for y in range(21)]
    run("texdata", lit + tex + plas.format(m="t"), points, "-ovn")
    run("tex_plain", lit + plas.format(m="void"), points, "-ovn")


if __name__ == "__main__":
    main()
