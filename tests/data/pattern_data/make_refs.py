#!/usr/bin/env python3
"""Radiance references for the data, picture, text and spectral patterns.

Each case is a glow square of radiance 1 in z = 0 (normal +z) modified by
one pattern, looked at straight down from z = 1 by `rtrace -h -ab 0 -ov`;
the radiance returned is the pattern's value at (x, y) = (Px, Py).

Writes, per case NAME: NAME.rad (the scene), NAME.rays (one ray a line:
origin, direction) and NAME.out (rtrace's output, one RGB a line), plus
the data files and pictures the scenes name. Run from this folder with
Radiance 6.0a (pyradiance 1.3.1) on PATH:

    PATH=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")/bin:$PATH \
        RAYPATH=.:$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")/lib python3 make_refs.py

The command for each case is `oconv NAME.rad > NAME.oct` and
`rtrace -h -ab 0 -ov NAME.oct < NAME.rays > NAME.out` (the .oct is deleted).
helvet.fnt is Radiance's (lib folder, branch auxiliary; public domain,
see its first line), copied from ../shared/radiance-tests/lib.
"""
import os
import struct
import subprocess

GLOW = """{pat} glow g 0 0 4 1 1 1 0
g polygon sq 0 0 12 -20 -20 0 20 -20 0 20 20 0 -20 20 0
"""


def write(name, text):
    with open(name, "w") as f:
        f.write(text)


def rays(points):
    return "".join(f"{x:.9g} {y:.9g} 1 0 0 -1\n" for x, y in points)


def grid(x0, x1, nx, y0, y1, ny):
    return [(x0 + (x1 - x0) * i / (nx - 1), y0 + (y1 - y0) * j / (ny - 1))
            for j in range(ny) for i in range(nx)]


def case(name, pattern, points):
    write(name + ".rad", pattern + GLOW.format(pat=pattern.split()[2]))
    write(name + ".rays", rays(points))
    with open(name + ".oct", "wb") as f:
        subprocess.run(["oconv", name + ".rad"], stdout=f, check=True)
    with open(name + ".rays") as fi, open(name + ".out", "w") as fo:
        subprocess.run(["rtrace", "-h", "-ab", "0", "-ov", name + ".oct"], stdin=fi, stdout=fo, check=True)
    os.remove(name + ".oct")


def rgbe(r, g, b):
    """Radiance's setcolr (truncating mantissas)."""
    import math
    d = max(r, g, b)
    if d <= 1e-32:
        return bytes(4)
    m, e = math.frexp(d)
    s = m * 256.0 / d
    return bytes([int(r * s), int(g * s), int(b * s), e + 128])


def picture(name, xr, yr, resline, pix, aspect=None):
    """A flat RGBE picture; pix(x, y) the colour at true position x from
    the left, y from the bottom; resline one of Radiance's 8 orders."""
    hdr = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n"
    if aspect is not None:
        hdr += f"PIXASPECT={aspect}\n"
    f = resline.split()
    ymajor = f[0][1] == "Y"
    first_dec, second_dec = f[0][0] == "-", f[2][0] == "-"
    body = bytearray()
    nscan, slen = int(f[1]), int(f[3])
    for s in range(nscan):
        for k in range(slen):
            a = nscan - 1 - s if first_dec else s
            b = slen - 1 - k if second_dec else k
            x, y = (b, a) if ymajor else (a, b)
            body += rgbe(*pix(x, y))
    with open(name, "wb") as fo:
        fo.write((hdr + "\n" + resline + "\n").encode() + bytes(body))


def main():
    # brightdata: 1-D evenly spaced, with points outside the range.
    write("ramp.dat", "# a ramp\n1\n0 2 5\n3 2 4 3 0.5\n")
    case("bright1d", "void brightdata ramp 4 noop ramp.dat . Px\n0\n0\n",
         [(x / 8.0 - 4.0, 0.0) for x in range(81)])
    # brightdata: 2-D, first axis explicit (uneven), second even, and the
    # pattern's function (A1 scales).
    write("grid.dat", "2\n0 0 4 -1 0 0.5 2\n-1 1 3\n"
          "1 2 3\n4 5 6\n7 8 9\n10 11 13\n")
    write("scale.cal", "f(v) = A1 * v;\n")
    case("bright2d", "void brightdata grid 5 f grid.dat scale.cal Py Px\n0\n1 0.5\n",
         grid(-2.5, 2.5, 21, -3.0, 4.0, 29))
    # brightdata: decreasing explicit axis.
    write("down.dat", "1\n0 0 4 3 2 0.5 -1\n5 1 2 8\n")
    case("brightdown", "void brightdata down 4 noop down.dat . Px\n0\n0\n",
         [(x / 8.0 - 4.0, 0.0) for x in range(81)])
    # colordata: two files, green reusing red's.
    write("cr.dat", "2\n0 1 2\n0 1 3\n0.1 0.5 0.9\n0.3 0.6 1.0\n")
    write("cb.dat", "2\n0 1 2\n0 0 3 0 0.25 1\n1 0 1\n0 1 0\n")
    case("colordata", "void colordata cd 9 noop noop noop cr.dat cr.dat cb.dat . Px Py\n0\n0\n",
         grid(-0.5, 1.5, 9, -0.5, 1.5, 9))

    # colorpict: 4 x 3 pictures, one per orientation, and a tall one with
    # PIXASPECT.
    def pix(x, y):
        return (0.1 + x, 0.05 + 0.5 * y, 1.0 / (1 + x + 4 * y))
    for k, res in enumerate(["-Y 3 +X 4", "+Y 3 +X 4", "-Y 3 -X 4", "+Y 3 -X 4",
                             "+X 4 -Y 3", "+X 4 +Y 3", "-X 4 -Y 3", "-X 4 +Y 3"]):
        picture(f"pic{k}.hdr", 4, 3, res, pix)
        case(f"colorpict{k}", f"void colorpict pic{k} 7 noop noop noop pic{k}.hdr . Px Py\n0\n0\n",
             grid(-0.3, 1.6, 11, -0.3, 1.3, 9))
    picture("tall.hdr", 2, 5, "-Y 5 +X 2", pix, aspect=0.5)
    case("colorpict_tall", "void colorpict tall 7 noop noop noop tall.hdr . Px Py\n0\n0\n",
         grid(-0.2, 1.2, 8, -0.2, 1.6, 10))

    # brighttext / colortext with helvet.fnt: a line, a file, spacings.
    write("two.txt", "Ab\nc d!\n")
    pts = grid(-0.5, 6.5, 141, -2.5, 0.5, 61)
    case("text_line", "void brighttext tl 4 helvet.fnt . Hi! You\n0\n11 0 0 0 1 0 0 0 -1 0 1 0.25\n", pts)
    case("text_file", "void brighttext tf 2 helvet.fnt two.txt\n0\n11 0 0 0 1 0 0 0 -1 0 1 0\n", pts)
    case("text_prop", "void brighttext tp 4 helvet.fnt . Hi! You\n0\n12 0 0 0 1 0 0 0 -1 0 1 0 0.2\n", pts)
    case("text_squeeze", "void brighttext ts 4 helvet.fnt . Hi! You\n0\n12 0 0 0 1 0 0 0 -1 0 1 0 -0.1\n", pts)
    case("text_zero", "void brighttext tz 4 helvet.fnt . Hi! You\n0\n12 0 0 0 1 0 0 0 -1 0 1 0 0\n", pts)
    # Oblique and scaled motion vectors, colour.
    case("colortext", "void colortext ct 3 helvet.fnt . Wq\n0\n15 0.5 1 0 1.5 0.3 0 0.4 -1.2 0 1 0.5 0.25 0 0.1 0.2\n",
         grid(-0.5, 4.0, 91, -2.0, 1.5, 71))

    # Spectra (one ray each: they are constant).
    one = [(0.0, 0.0)]
    specs = {
        "spec_flat": "8 380 780 1 1 1 1 1 1",
        "spec_ramp": "9 400 700 0 .2 .4 .6 .8 1 1.2",
        "spec_narrow": "5 500 560 1 2 3",
        "spec_down": "7 700 400 1 .5 .2 .1 0",
        "spec_wide": "12 300 900 1 0 1 0 1 0 1 0 1 0",
        "spec_three": "5 780 380 .2 .4 .6",
    }
    for name, reals in specs.items():
        case(name, f"void spectrum sp 0 0 {reals}\n", one)
    write("spec1.dat", "1\n400 700 4\n0.2 0.4 0.8 1.0\n")
    case("specfile_even", "void specfile sp 1 spec1.dat 0 0\n", one)
    write("spec2.dat", "1\n0 0 5 380 450 500 600 780\n1 0 2 0.5 1\n")
    case("specfile_uneven", "void specfile sp 1 spec2.dat 0 0\n", one)
    # specdata: 2-D, the last axis wavelength; specfunc: a step function
    # whose step falls on a sampling boundary (rtrace jitters samples).
    write("specd.dat", "2\n0 1 2\n400 700 4\n1 0 0 0\n0 0 0 1\n")
    case("specdata", "void specdata sd 4 noop specd.dat . Px\n0\n0\n",
         [(x / 4.0 - 0.5, 0.0) for x in range(9)])
    write("step.cal", "stepf(w) = if(w - 580, 1, 0.25);\n")
    case("specfunc", "void specfunc sf 2 stepf step.cal\n0\n2 380 780\n", one)

    # specpict: hyperspectral pictures (flat, nc + 1 bytes a pixel).
    for name, nc in [("spic6", 6), ("spic12", 12)]:
        body = bytearray()
        for y in range(3):          # scanlines from the top
            for x in range(4):
                body += bytes([(40 * k + 50 * x + 30 * y) % 256 for k in range(nc)] + [128 + (x + y) % 3])
        with open(name + ".hsr", "wb") as fo:
            fo.write(f"#?RADIANCE\nNCOMP={nc}\nWAVELENGTH_SPLITS= 780 588 480 380\nFORMAT=Radiance_spectra\n\n-Y 3 +X 4\n".encode() + bytes(body))
        case(f"specpict{nc}", f"void specpict sp 5 noop {name}.hsr . Px Py\n0\n0\n", grid(-0.3, 1.6, 11, -0.3, 1.3, 9))


if __name__ == "__main__":
    main()
