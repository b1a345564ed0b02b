//! Native `!genbox`: Radiance's `genbox` (src/gen/genbox.c), text for text.
//!
//! ```text
//! genbox material name xsize ysize zsize [-i] [-r radius | -b bevel]
//! ```
//!
//! Makes a box from the origin to (xsize, ysize, zsize) out of six polygons
//! named `name.1540` etc. With `-b` the edges are bevelled (6 faces, 12
//! bevels, 8 corner triangles); with `-r` they are rounded instead (6 faces,
//! 12 cylinders, 8 spheres). `-i` turns the normals inward as Radiance 6.0a
//! does: every vertex is mirrored through the box's centre (same names).
//! Numbers are printed with C's `%18.12g`, as genbox does, so the output
//! matches Radiance's byte for byte. Radiance's mesh forms (`-o`, and `-r`
//! with `-i` or `-n N`, which tessellate the rounded edges into polygons)
//! are refused.

use std::fmt::Write;

/// Identifier letters genbox uses for vertex numbers (its `let[]`).
const LET: &[u8; 64] = b"0123456789._ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";

use super::super::cformat::fmt_g;
use super::header;

const USAGE: &str = "usage: genbox material name xsize ysize zsize [-i] [-b bevel | -r round [-n nsegs][-s]] [-o]";

struct Gen<'a> {
    out: String,
    mat: &'a str,
    name: &'a str,
    size: [f64; 3],
    bevel: f64,
    reverse: bool,
}

impl Gen<'_> {
    fn num(&mut self, x: f64) {
        let _ = write!(self.out, "\t{:>18}", fmt_g(x, 12));
    }

    /// Bits 0-2 pick the far side per axis, bits 3-5 pull that axis in by the bevel.
    fn vertex(&mut self, v: u32) {
        let mut v = v;
        for i in 0..3 {
            let far = (v & 1 != 0) ^ self.reverse;
            let x = if v & 0o10 != 0 {
                if far {
                    self.size[i] - self.bevel
                } else {
                    self.bevel
                }
            } else if far {
                self.size[i]
            } else {
                0.0
            };
            self.num(x);
            v >>= 1;
        }
        self.out.push('\n');
    }

    fn polygon(&mut self, vs: &[u32]) {
        let id: String = vs.iter().map(|&v| LET[v as usize] as char).collect();
        let _ = write!(
            self.out,
            "\n{} polygon {}.{}\n0\n0\n{}\n",
            self.mat,
            self.name,
            id,
            3 * vs.len()
        );
        for &v in vs {
            self.vertex(v);
        }
    }

    fn cylinder(&mut self, v0: u32, v1: u32) {
        let _ = write!(
            self.out,
            "\n{} cylinder {}.{}{}\n0\n0\n7\n",
            self.mat, self.name, LET[v0 as usize] as char, LET[v1 as usize] as char
        );
        self.vertex(v0);
        self.vertex(v1);
        self.num(self.bevel);
        self.out.push('\n');
    }

    fn sphere(&mut self, v0: u32) {
        let _ = write!(
            self.out,
            "\n{} sphere {}.{}\n0\n0\n4\n",
            self.mat,
            self.name,
            LET[v0 as usize] as char
        );
        self.vertex(v0);
        self.num(self.bevel);
        self.out.push('\n');
    }
}

/// Runs genbox (`words[0]` is the program name) and returns its output.
pub fn genbox(words: &[String]) -> Result<String, String> {
    let args = &words[1..];
    if args.len() < 5 {
        return Err(USAGE.into());
    }
    let number = |s: &String| -> Result<f64, String> {
        s.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{s}' is not a number; {USAGE}"))
    };
    let size = [number(&args[2])?, number(&args[3])?, number(&args[4])?];
    if size.iter().any(|&x| x <= 0.0) {
        return Err(format!("sizes must be positive; {USAGE}"));
    }
    let (mut bevel, mut round, mut reverse, mut nsegs) = (0.0, false, false, 1);
    let mut i = 5;
    while i < args.len() {
        let opt = args[i].as_str();
        let value = || args.get(i + 1).ok_or_else(|| format!("'{opt}' needs a number; {USAGE}"));
        match opt {
            "-r" | "-b" => {
                round |= opt == "-r";
                bevel = number(value()?)?;
                if bevel <= 0.0 {
                    return Err(format!("'{opt}' needs a positive size; {USAGE}"));
                }
                i += 1;
            }
            "-n" => {
                nsegs = value()?.parse::<u32>().ok().filter(|&n| n > 0).ok_or_else(|| format!("'-n' needs a positive count; {USAGE}"))?;
                i += 1;
            }
            "-i" => reverse = true,
            "-s" => {}
            "-o" => return Err("-o writes Wavefront .OBJ, not a scene; leave it out".into()),
            other => return Err(format!("unknown option '{other}'; {USAGE}")),
        }
        i += 1;
    }
    // Radiance rounds with a mesh of 2^k segments when -i (32 by default)
    // or -n asks for more than one.
    if round && (if reverse && nsegs == 1 { 32 } else { nsegs }) > 2 {
        return Err(
            "rounded edges in segments (-r with -i or -n) make a polygon mesh, which is not supported natively yet"
                .into(),
        );
    }
    let mut g = Gen {
        out: String::new(),
        mat: &args[0],
        name: &args[1],
        size,
        bevel,
        reverse,
    };
    g.out = header(words);
    if bevel > 0.0 {
        for f in [
            [0o51, 0o55, 0o54, 0o50],
            [0o64, 0o66, 0o62, 0o60],
            [0o32, 0o33, 0o31, 0o30],
            [0o53, 0o52, 0o56, 0o57],
            [0o65, 0o61, 0o63, 0o67],
            [0o36, 0o34, 0o35, 0o37],
        ] {
            g.polygon(&f);
        }
        if round {
            for (a, b) in [
                (0o70, 0o71),
                (0o70, 0o74),
                (0o70, 0o72),
                (0o73, 0o71),
                (0o73, 0o72),
                (0o73, 0o77),
                (0o75, 0o71),
                (0o75, 0o74),
                (0o75, 0o77),
                (0o76, 0o72),
                (0o76, 0o74),
                (0o76, 0o77),
            ] {
                g.cylinder(a, b);
            }
            for v in 0o70..=0o77 {
                g.sphere(v);
            }
        } else {
            for f in [
                [0o31, 0o51, 0o50, 0o30],
                [0o60, 0o62, 0o32, 0o30],
                [0o50, 0o54, 0o64, 0o60],
                [0o34, 0o36, 0o66, 0o64],
                [0o37, 0o57, 0o56, 0o36],
                [0o52, 0o62, 0o66, 0o56],
                [0o52, 0o53, 0o33, 0o32],
                [0o57, 0o67, 0o63, 0o53],
                [0o61, 0o31, 0o33, 0o63],
                [0o65, 0o67, 0o37, 0o35],
                [0o55, 0o51, 0o61, 0o65],
                [0o34, 0o54, 0o55, 0o35],
            ] {
                g.polygon(&f);
            }
            for c in [
                [0o30, 0o50, 0o60],
                [0o51, 0o31, 0o61],
                [0o32, 0o62, 0o52],
                [0o64, 0o54, 0o34],
                [0o36, 0o56, 0o66],
                [0o65, 0o35, 0o55],
                [0o53, 0o63, 0o33],
                [0o37, 0o67, 0o57],
            ] {
                g.polygon(&c);
            }
        }
    } else if bevel == 0.0 {
        for f in [
            [1, 5, 4, 0],
            [4, 6, 2, 0],
            [2, 3, 1, 0],
            [3, 2, 6, 7],
            [5, 1, 3, 7],
            [6, 4, 5, 7],
        ] {
            g.polygon(&f);
        }
    }
    Ok(g.out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        format!("genbox {s}").split_whitespace().map(String::from).collect()
    }

    #[test]
    fn percent_g_matches_c() {
        let cases = [
            (0.0, "0"),
            (1.0, "1"),
            (0.5, "0.5"),
            (552.8, "552.8"),
            (0.1, "0.1"),
            (1e-5, "1e-05"),
            (123456789012.0, "123456789012"),
            (1234567890123.0, "1.23456789012e+12"),
            (-2.5e-7, "-2.5e-07"),
            (0.0001, "0.0001"),
            (1.0 / 3.0, "0.333333333333"),
            (999999999999.9, "1e+12"),
        ];
        for (x, want) in cases {
            assert_eq!(fmt_g(x, 12), want, "{x}");
        }
    }

    #[test]
    fn plain_box_matches_genbox_output() {
        let out = genbox(&args("white box 1 2 3")).unwrap();
        let v = |x: &str, y: &str, z: &str| format!("\t{x:>18}\t{y:>18}\t{z:>18}\n");
        let face = |id: &str, p: [(&str, &str, &str); 4]| {
            let mut s = format!("\nwhite polygon box.{id}\n0\n0\n12\n");
            for (x, y, z) in p {
                s += &v(x, y, z);
            }
            s
        };
        let mut want = String::from("# genbox white box 1 2 3\n");
        want += &face(
            "1540",
            [
                ("1", "0", "0"),
                ("1", "0", "3"),
                ("0", "0", "3"),
                ("0", "0", "0"),
            ],
        );
        want += &face(
            "4620",
            [
                ("0", "0", "3"),
                ("0", "2", "3"),
                ("0", "2", "0"),
                ("0", "0", "0"),
            ],
        );
        want += &face(
            "2310",
            [
                ("0", "2", "0"),
                ("1", "2", "0"),
                ("1", "0", "0"),
                ("0", "0", "0"),
            ],
        );
        want += &face(
            "3267",
            [
                ("1", "2", "0"),
                ("0", "2", "0"),
                ("0", "2", "3"),
                ("1", "2", "3"),
            ],
        );
        want += &face(
            "5137",
            [
                ("1", "0", "3"),
                ("1", "0", "0"),
                ("1", "2", "0"),
                ("1", "2", "3"),
            ],
        );
        want += &face(
            "6457",
            [
                ("0", "2", "3"),
                ("0", "0", "3"),
                ("1", "0", "3"),
                ("1", "2", "3"),
            ],
        );
        assert_eq!(out, want);
    }

    #[test]
    fn inward_mirrors_vertices_through_the_centre() {
        // As Radiance 6.0a's genbox: face 1540 (y = 0) moves to y = 1.
        let out = genbox(&args("m b 1 1 1 -i")).unwrap();
        let first: Vec<&str> = out.lines().skip(6).take(4).collect();
        let v = |x: &str, y: &str, z: &str| format!("\t{x:>18}\t{y:>18}\t{z:>18}");
        assert_eq!(
            first,
            [
                v("0", "1", "1"),
                v("0", "1", "0"),
                v("1", "1", "0"),
                v("1", "1", "1")
            ]
        );
    }

    #[test]
    fn bevelled_and_rounded_counts_and_names() {
        let b = genbox(&args("m b 2 2 2 -b 0.5")).unwrap();
        assert_eq!(b.matches(" polygon ").count(), 26);
        let v = |x: &str, y: &str, z: &str| format!("\t{x:>18}\t{y:>18}\t{z:>18}\n");
        // Face 051 055 054 050: x pulled in from the far side, z from the near side.
        assert!(b.contains(&format!(
            "\nm polygon b.dhgc\n0\n0\n12\n{}",
            v("1.5", "0", "0.5")
        )));
        assert!(
            b.contains("\nm polygon b.Mck\n0\n0\n9\n"),
            "corner 030 050 060"
        );
        let r = genbox(&args("m b 2 2 2 -r 0.25")).unwrap();
        assert_eq!(
            (
                r.matches(" polygon ").count(),
                r.matches(" cylinder ").count(),
                r.matches(" sphere ").count()
            ),
            (6, 12, 8)
        );
        let rad = format!("\t{:>18}\n", "0.25");
        let cyl = format!(
            "\nm cylinder b.st\n0\n0\n7\n{}{}{rad}",
            v("0.25", "0.25", "0.25"),
            v("1.75", "0.25", "0.25")
        );
        assert!(r.contains(&cyl));
        assert!(r.contains(&format!(
            "\nm sphere b.z\n0\n0\n4\n{}{rad}",
            v("1.75", "1.75", "1.75")
        )));
    }

    #[test]
    fn bad_arguments() {
        assert!(genbox(&args("m b 1 1")).unwrap_err().starts_with("usage"));
        assert!(genbox(&args("m b 1 x 1"))
            .unwrap_err()
            .contains("'x' is not a number"));
        assert!(genbox(&args("m b 1 1 1 -r")).is_err());
        assert!(genbox(&args("m b 1 1 1 -q")).is_err());
        assert!(genbox(&args("m b 1 0 1")).unwrap_err().contains("positive"));
        assert!(genbox(&args("m b 1 1 1 -b 0")).unwrap_err().contains("positive"));
        assert!(genbox(&args("m b 1 1 1 -r .1 -i")).unwrap_err().contains("polygon mesh"));
        assert!(genbox(&args("m b 1 1 1 -r .1 -n 4")).unwrap_err().contains("polygon mesh"));
        assert!(genbox(&args("m b 1 1 1 -o")).unwrap_err().contains("OBJ"));
    }
}
