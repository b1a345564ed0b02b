//! The BSDF materials against Radiance's own evaluation of the files in
//! tests/data/bsdf (`radiance_values.txt`, from scripts/bsdf_reference.py):
//! values at 48 direction pairs per file (all four pairings of sides), the
//! Lambertian parts, and the non-diffuse hemispherical totals
//! (SDdirectHemi) at 16 incident directions; and energy where the data is
//! physical.
//!
//! Tolerances: Radiance perturbs each value by a position hash, at most
//! ±3·10⁻⁴ relative for matrices (bsdf_m.c) and ±2·10⁻⁴ for trees
//! (bsdf_t.c); our values are f32 (10⁻⁷). A matrix's Lambertian part is
//! its smallest value, perturbed (3·10⁻⁴ of it), and the non-diffuse
//! totals lose it over π: those carry 3·10⁻⁴ of the Lambertian part besides
//! 10⁻⁵ relative.

use super::*;
use crate::scene::bsdf::{xml, BsdfFile};
use std::path::Path;

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bsdf").join(name)
}

fn material(name: &str) -> BsdfMaterial {
    let f = xml::load(&data(name)).unwrap_or_else(|e| panic!("{e}"));
    BsdfMaterial::new(&f, Vec3::Y, &[], false)
}

/// A direction from (θ, φ) in degrees, pointing away (pyradiance's vec_from_deg).
fn from_deg(t: f64, p: f64) -> [f64; 3] {
    let (t, p) = (t.to_radians(), p.to_radians());
    [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()]
}

/// The recorded lines of kind `what` for `file`, as numbers.
fn recorded(what: &str, file: &str) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(data("radiance_values.txt")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some(what) && w.next() == Some(file)).then(|| w.map(|x| x.parse().unwrap()).collect())
        })
        .collect();
    assert!(!rows.is_empty(), "no {what} lines for {file}");
    rows
}

const FILES: [&str; 6] = ["sawtooth.xml", "testBSDF.xml", "klems_quarter.xml", "klems_half.xml", "tt3.xml", "tt4.xml"];

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs() + 1e-6
}

#[test]
fn values_match_radiance_at_direction_pairs() {
    for f in FILES {
        let m = material(f);
        let rel = if f.starts_with("tt") || f.starts_with("test") { 2.5e-4 } else { 3.5e-4 };
        let mut nonzero = 0;
        for r in recorded("eval", f) {
            let (wi, wo) = (from_deg(r[0], r[1]), from_deg(r[2], r[3]));
            let got = m.value(wi, wo);
            for c in 0..3 {
                assert!(close(got[c] as f64, r[4 + c], rel), "{f}: {:?} -> {:?}: {got:?} vs Radiance {:?}", &r[..2], &r[2..4], &r[4..]);
            }
            nonzero += (r[4] > 0.0) as usize;
        }
        assert!(nonzero >= 12, "{f}: only {nonzero} non-zero pairs compared");
    }
}

#[test]
fn lambertian_parts_match_radiance() {
    for f in FILES {
        let m = material(f);
        let r = &recorded("lamb", f)[0];
        let got = [m.diffuse_reflectance(true), m.diffuse_reflectance(false), m.diffuse_transmittance(true), m.diffuse_transmittance(false)];
        for k in 0..4 {
            assert!(close(got[k][1] as f64, r[k], 3e-4), "{f} part {k}: {} vs Radiance {}", got[k][1], r[k]);
        }
    }
}

#[test]
fn hemispherical_totals_match_radiance() {
    for f in FILES {
        let m = material(f);
        for r in recorded("hemi", f) {
            let wi = from_deg(r[0], r[1]);
            let (hr, ht) = m.non_diffuse_albedo(wi);
            let front = wi[2] > 0.0;
            let (lr, lt) = (m.diffuse_reflectance(front)[1] as f64, m.diffuse_transmittance(front)[1] as f64);
            let all = hr + ht + lr + lt;
            for (name, got, want, lamb) in [("reflection", hr, r[2], lr), ("transmission", ht, r[3], lt), ("total", all, r[4], lr + lt)] {
                assert!((got - want).abs() <= 1e-5 * want + 3e-4 * lamb + 1e-7, "{f} {name} from {:?}: {got} vs Radiance {want}", &r[..2]);
            }
        }
    }
}

#[test]
fn albedo_at_most_one_where_the_data_is_physical() {
    // The generated files (aniso.cal, iso.cal) conserve energy; testBSDF.xml does not.
    for f in ["sawtooth.xml", "klems_quarter.xml", "klems_half.xml", "tt3.xml", "tt4.xml"] {
        let m = material(f);
        for t in (0..180).step_by(5).filter(|t| *t != 90) {
            for p in [0.0, 77.0, 200.0] {
                let wi = from_deg(t as f64 + 0.5, p);
                let (hr, ht) = m.non_diffuse_albedo(wi);
                let front = wi[2] > 0.0;
                let all = hr + ht + mean(m.diffuse_reflectance(front)) as f64 + mean(m.diffuse_transmittance(front)) as f64;
                assert!(all <= 1.0, "{f} from θ = {t}: albedo {all}");
            }
        }
    }
}

#[test]
fn reciprocity_holds_where_the_function_had_it() {
    // aniso.cal and iso.cal are reciprocal: f(i, o) = f(o, i). A Klems matrix
    // keeps it up to its patch averages; compare at patch centres, where
    // both directions fall in patches of the same size.
    let m = material("klems_quarter.xml");
    let b = crate::scene::bsdf::Basis::standard("LBNL/Klems Quarter").unwrap();
    let mut n = 0;
    for i in (0..b.len()).step_by(3) {
        for o in (1..b.len()).step_by(5) {
            let a = b.direction(i, [0.5, 0.5]);
            let c = b.direction(o, [0.5, 0.5]);
            let back = [c[0], c[1], -c[2]];
            for (x, y) in [(a, c), (a, back)] {
                let (f, g) = (m.value(x, y)[1] as f64, m.value(y, x)[1] as f64);
                // 64 samples per patch pair (bsdf2klems -n 64) of a smooth function: within 15 %.
                assert!((f - g).abs() <= 0.15 * f.max(g), "patches {i}, {o}: {f} vs {g}");
                n += 1;
            }
        }
    }
    assert!(n > 100);
}

#[test]
fn up_vector_turns_the_frame() {
    // An anisotropic tree seen with up = x instead of y: the same value for directions turned by 90°.
    let f = xml::load(&data("tt4.xml")).unwrap();
    let (a, b) = (BsdfMaterial::new(&f, Vec3::Y, &[], false), BsdfMaterial::new(&f, Vec3::X, &[], false));
    let at = |m: &BsdfMaterial, d: Vec3, w: Vec3| At { m, n: Vec3::Z, front: true }.eval(d, w);
    let (d, w) = (Vec3::new(0.3, 0.4, -0.866).normalize(), Vec3::new(-0.5, 0.2, 0.84).normalize());
    // up = x: local y is world x, local x = up × z = −y: world (x, y) is local (−y, x)... turned by −90°.
    let turn = |v: Vec3| Vec3::new(v.y, -v.x, v.z);
    let (va, vb) = (at(&a, d, w), at(&b, turn(d), turn(w)));
    assert!(va[1] > 0.0 && (va[1] - vb[1]).abs() < 1e-6 * va[1], "{va:?} vs {vb:?}");
    assert_ne!(at(&a, d, w), at(&a, turn(d), turn(w)), "the data is anisotropic");
}


/// A clear aperture on the Klems quarter basis: 0.7 straight through
/// (the diagonal, as a BSDF 0.7/Ω of each patch) over a uniform 0.02/sr.
fn aperture_file() -> BsdfFile {
    let b = crate::scene::bsdf::Basis::standard("LBNL/Klems Quarter").unwrap();
    let n = b.len();
    let mut data = String::new();
    for o in 0..n {
        for i in 0..n {
            let v = 0.02 + if i == o { 0.7 / b.proj_solid_angle(i) } else { 0.0 };
            data += &format!("{v:.7} ");
        }
        data.push('\n');
    }
    let doc = format!(
        "<WindowElement><Optical><Layer><DataDefinition><IncidentDataStructure>Columns</IncidentDataStructure></DataDefinition>\n\
         <WavelengthData><Wavelength>Visible</Wavelength><WavelengthDataBlock><WavelengthDataDirection>Transmission Back</WavelengthDataDirection>\n\
         <ColumnAngleBasis>LBNL/Klems Quarter</ColumnAngleBasis><RowAngleBasis>LBNL/Klems Quarter</RowAngleBasis>\n\
         <ScatteringData>{data}</ScatteringData></WavelengthDataBlock></WavelengthData></Layer></Optical></WindowElement>"
    );
    xml::parse(&doc, "aperture.xml").unwrap()
}

#[test]
fn absdf_through_part_is_the_peak_less_the_diffuse() {
    // compute_through's rules on this matrix: the through patch is the
    // finest-cell sample that stands out, its value × Ω less the Lambertian
    // 0.02 (taken out of the matrix as π·0.02) is 0.7; the surround is the
    // uniform rest. From either side (the back borrows the front's data).
    let m = BsdfMaterial::new(&aperture_file(), Vec3::Y, &[], true);
    for v in [[0.0, 0.0, 1.0], from_deg(35.0, 100.0), from_deg(180.0, 0.0), from_deg(150.0, 10.0)] {
        let (c, r2) = m.through(v).expect("a clear peak");
        assert!(c.iter().all(|&x| (x - 0.7).abs() < 1e-5), "{v:?}: {c:?}");
        assert!((r2 - 0.07134).abs() < 1e-4, "the finest patch: {r2}");
    }
    // No peak without the diagonal, nor in a BSDF without transmission.
    assert!(material("klems_quarter.xml").through([0.0, 0.0, 1.0]).is_none());
    assert!(material("sawtooth.xml").through([0.0, 0.0, 1.0]).is_none());
    // Eye paths go straight through with the peak's share, and leave out
    // scattered samples near it: the mean throughput is what is not in the peak's patch, plus 0.7.
    let at = At { m: &m, n: Vec3::Z, front: true };
    let d = -Vec3::Z;
    let mut rng = Rng::new(3, 4);
    let (mut straight, mut sum, n) = (0.0, 0.0, 100_000);
    for _ in 0..n {
        if let Some(s) = at.sample(&Context::new(Mode::Radiance), d, &mut rng) {
            sum += s.weight[1] as f64;
            straight += (s.delta && s.dir == d) as u8 as f64 * s.weight[1] as f64;
        }
    }
    let (hr, ht) = m.non_diffuse_albedo([0.0, 0.0, 1.0]);
    assert!(hr == 0.0 && (ht - 0.7).abs() < 1e-5, "only the diagonal is left above the Lambertian part: {ht}");
    // Through: 0.7 on average; scattered: the diagonal's 0.7 all lies in the left-out patch.
    assert!((straight / n as f64 - 0.7).abs() < 0.01 && (sum / n as f64 - 0.7).abs() < 0.01, "{straight} {sum}");
}
