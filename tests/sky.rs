//! Checks the native sky generators against real Radiance output and the
//! sky functions against closed-form and model integrals.
//!
//! The expected texts below were produced by Radiance 6.0a's own `gensky`
//! and `gendaylit` (the binaries shipped in the `pyradiance==1.3.1` wheel),
//! not by this crate; only gendaylit's first line was shortened from its
//! absolute program path. Every number must agree within 1% (or one unit of
//! the last printed digit), and every word and line exactly.
//! `scripts/compare_gensky.py` repeats the comparison live for more cases.

use glam::DVec3;
use slowlight::scene::sky::{gendaylit, gensky, SkyFunc};
use std::f64::consts::PI;

fn words(a: &str) -> Vec<String> {
    a.split_whitespace().map(String::from).collect()
}

/// Step size a number was printed with: "3.285e+01" -> 0.01, "0.5" -> 0.1.
fn resolution(tok: &str) -> f64 {
    let lower = tok.to_ascii_lowercase();
    let (mant, exp) = lower.split_once('e').unwrap_or((&lower, "0"));
    let decimals = mant.split_once('.').map_or(0, |(_, f)| f.len()) as i32;
    10f64.powi(exp.parse::<i32>().unwrap_or(0) - decimals)
}

/// Asserts `ours` matches Radiance's `theirs` line by line and word by word,
/// numbers within 1% or one printed unit.
fn assert_matches_radiance(case: &str, ours: &str, theirs: &str) {
    let (a, b): (Vec<&str>, Vec<&str>) = (
        ours.lines().collect(),
        theirs.trim_start().lines().collect(),
    );
    assert_eq!(
        a.len(),
        b.len(),
        "{case}: line count\n--- ours\n{ours}--- Radiance\n{theirs}"
    );
    for (n, (la, lb)) in a.iter().zip(&b).enumerate() {
        let (ta, tb): (Vec<&str>, Vec<&str>) = (
            la.split_whitespace().collect(),
            lb.split_whitespace().collect(),
        );
        assert_eq!(
            ta.len(),
            tb.len(),
            "{case} line {}: '{la}' vs '{lb}'",
            n + 1
        );
        for (x, y) in ta.iter().zip(&tb) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(fx), Ok(fy)) => {
                    let tol = (0.01 * fy.abs()).max(resolution(y) * 1.01);
                    assert!(
                        (fx - fy).abs() <= tol,
                        "{case} line {}: {x} vs Radiance {y}",
                        n + 1
                    );
                }
                _ => assert_eq!(x, y, "{case} line {}", n + 1),
            }
        }
    }
}

/// The real arguments of the `brightfunc skyfunc` primitive in `text`.
fn skyfunc_of(text: &str) -> SkyFunc {
    let lines: Vec<&str> = text.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("void brightfunc skyfunc"))
        .expect("no skyfunc");
    let strings: Vec<String> = lines[at + 1]
        .split_whitespace()
        .skip(1)
        .map(String::from)
        .collect();
    let reals: Vec<f64> = lines[at + 3]
        .split_whitespace()
        .skip(1)
        .map(|w| w.parse().unwrap())
        .collect();
    SkyFunc::from_brightfunc(&strings, &reals).unwrap()
}

/// Cosine-weighted integral of `f` over the upper hemisphere (midpoint rule
/// in cos(theta) and phi), i.e. the horizontal irradiance of the sky.
fn horizontal_integral(f: &SkyFunc) -> f64 {
    let (nmu, nphi) = (2000, 720);
    let mut sum = 0.0;
    for i in 0..nmu {
        let mu = (i as f64 + 0.5) / nmu as f64;
        let s = (1.0 - mu * mu).sqrt();
        for j in 0..nphi {
            let phi = (j as f64 + 0.5) / nphi as f64 * 2.0 * PI;
            sum += f.eval(DVec3::new(s * phi.cos(), s * phi.sin(), mu)) * mu;
        }
    }
    sum * (1.0 / nmu as f64) * (2.0 * PI / nphi as f64)
}

/// The number after `prefix` in a `# ...` comment line.
fn comment_value(text: &str, prefix: &str) -> f64 {
    let line = text.lines().find(|l| l.starts_with(prefix)).expect(prefix);
    line[prefix.len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

/// (arguments, Radiance gensky's output)
const GENSKY: &[(&str, &str)] = &[
    (
        "3 21 12 -c -a 40 -o 105 -m 105",
        r#"
# gensky 3 21 12 -c -a 40 -o 105 -m 105
# Local solar time: 11.88
# Solar altitude and azimuth: 49.6 -2.9
# Ground ambient level: 25.5

void brightfunc skyfunc
2 skybr skybright.cal
0
3 2 3.285e+01 5.110e+00
"#,
    ),
    (
        "6 21 10:30 +s",
        r#"
# gensky 6 21 10:30 +s
# Local solar time: 10.34
# Solar altitude and azimuth: 64.3 -63.1
# Ground ambient level: 15.7

void light solar
0
0
3 7.096e+06 7.096e+06 7.096e+06

solar source sun
0
0
4 0.386122 -0.195839 0.901419 0.5

void brightfunc skyfunc
2 skybr skybright.cal
0
7 1 1.788e+01 2.757e+01 1.065e+00 0.386122 -0.195839 0.901419
"#,
    ),
    (
        "12 1 +14.5 +i -a -33.9 -o -151.2 -m -150",
        r#"
# gensky 12 1 +14.5 +i -a -33.9 -o -151.2 -m -150
# Local solar time: 14.50
# Solar altitude and azimuth: 55.1 99.8
# Ground ambient level: 22.7

void light solar
0
0
3 1.047e+06 1.047e+06 1.047e+06

solar source sun
0
0
4 -0.564000 0.097563 0.819991 0.5

void brightfunc skyfunc
2 skybr skybright.cal
0
7 4 2.412e+01 7.811e+00 9.807e-01 -0.564000 0.097563 0.819991
"#,
    ),
    (
        "-ang 45 30 -s",
        r#"
# gensky -ang 45 30 -s
# Ground ambient level: 14.8

void brightfunc skyfunc
2 skybr skybright.cal
0
7 1 9.563e+00 2.124e+01 5.707e-01 -0.353553 -0.612372 0.707107
"#,
    ),
    (
        "9 15 9 -i -a 52.5 -o -13.4 -m -15",
        r#"
# gensky 9 15 9 -i -a 52.5 -o -13.4 -m -15
# Local solar time: 8.97
# Solar altitude and azimuth: 27.2 -53.2
# Ground ambient level: 16.9

void brightfunc skyfunc
2 skybr skybright.cal
0
7 4 1.290e+01 4.947e+00 1.061e+00 0.712286 -0.532451 0.457324
"#,
    ),
    (
        "6 21 12 +s -y 2020",
        r#"
# gensky 6 21 12 +s -y 2020
# Local solar time: 11.83
# Solar altitude and azimuth: 75.5 -9.3
# Ground ambient level: 18.2

void light solar
0
0
3 7.176e+06 7.176e+06 7.176e+06

solar source sun
0
0
4 0.040592 -0.247838 0.967951 0.5

void brightfunc skyfunc
2 skybr skybright.cal
0
7 1 3.151e+01 3.017e+01 1.644e+00 0.040592 -0.247838 0.967951
"#,
    ),
    (
        "7 4 12PDT +s -a 47.6 -o 122.3",
        r#"
# gensky 7 4 12PDT +s -a 47.6 -o 122.3
# Local solar time: 10.78
# Solar altitude and azimuth: 61.3 -37.0
# Ground ambient level: 15.5

void light solar
0
0
3 7.063e+06 7.063e+06 7.063e+06

solar source sun
0
0
4 0.289276 -0.383640 0.877006 0.5

void brightfunc skyfunc
2 skybr skybright.cal
0
7 1 1.591e+01 2.676e+01 9.534e-01 0.289276 -0.383640 0.877006
"#,
    ),
    (
        "12 21 20 +s",
        r#"
# gensky 12 21 20 +s
# Local solar time: 19.91
# Solar altitude and azimuth: -36.3 86.8
# Ground ambient level: 0.0

void brightfunc skyfunc
2 skybr skybright.cal
0
7 1 0.000e+00 0.000e+00 2.961e-01 -0.805160 -0.044797 -0.591363
"#,
    ),
    (
        "6 21 12 +s -a 23.4 -o 120",
        r#"
# gensky 6 21 12 +s -a 23.4 -o 120
# Local solar time: 11.98
# Solar altitude and azimuth: 89.7 -99.1
# warning - sun too close to zenith, reducing altitude to 87 degrees
# Ground ambient level: 52.4

void light solar
0
0
3 7.210e+06 7.210e+06 7.210e+06

solar source sun
0
0
4 0.051682 0.008249 0.998630 0.5

void brightfunc skyfunc
2 skybr skybright.cal
0
7 1 1.486e+02 3.799e+01 2.714e+00 0.051682 0.008249 0.998630
"#,
    ),
    (
        "6 21 12 -u -B 150",
        r#"
# gensky 6 21 12 -u -B 150
# Local solar time: 11.84
# Solar altitude and azimuth: 75.5 -8.8
# Ground ambient level: 47.7

void brightfunc skyfunc
2 skybr skybright.cal
0
3 3 4.775e+01 9.549e+00
"#,
    ),
];

/// (arguments, Radiance gendaylit's output)
const GENDAYLIT: &[(&str, &str)] = &[
    (
        "6 21 12 -W 800 120",
        r#"
# gendaylit 6 21 12 -W 800 120
# Local solar time: 11.84
# Solar altitude and azimuth: 75.5 -8.8
# epsilon, delta, atmospheric precipitable water content : 7.5558 0.0937 2.0000 

void light solar
0
0
3 6.808e+06 6.808e+06 6.808e+06

solar source sun
0
0
4 0.038267 -0.247596 0.968107 0.533000

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 3.386e+01 3.488e+01 -0.994264 -0.222785 24.384671 -5.863408 1.524523 0.038267 -0.247596 0.968107 
"#,
    ),
    (
        "6 21 12 -G 600 100 -O 1 -s",
        r#"
# gendaylit 6 21 12 -G 600 100 -O 1 -s
# Local solar time: 11.84
# Solar altitude and azimuth: 75.5 -8.8
# epsilon, delta, atmospheric precipitable water content : 7.0946 0.0781 2.0000 

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 3.945e+01 7.312e+00 -1.002334 -0.234942 24.885661 -6.074280 1.493314 0.038267 -0.247596 0.968107 
"#,
    ),
    (
        "6 21 12 -L 80000 20000 -O 2 -y 2021",
        r#"
# gendaylit 6 21 12 -L 80000 20000 -O 2 -y 2021
# Local solar time: 11.83
# Solar altitude and azimuth: 75.5 -9.3
# epsilon, delta, atmospheric precipitable water content : 5.7065 0.1268 2.0000 

void light solar
0
0
3 1.177e+09 1.177e+09 1.177e+09

solar source sun
0
0
4 0.040391 -0.247823 0.967963 0.533000

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 6.866e+03 6.051e+03 -0.947396 -0.214674 17.827229 -3.936358 0.686914 0.040391 -0.247823 0.967963 
"#,
    ),
    (
        "12 1 14 -W 50 180 -a -33.9 -o -151.2 -m -150",
        r#"
# gendaylit 12 1 14 -W 50 180 -a -33.9 -o -151.2 -m -150
# Local solar time: 14.27
# Solar altitude and azimuth: 57.9 102.6
# epsilon, delta, atmospheric precipitable water content : 1.2349 0.1508 2.0000 

void light solar
0
0
3 4.045e+05 4.045e+05 4.045e+05

solar source sun
0
0
4 -0.518189 0.115960 0.847368 0.533000

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 3.006e+01 7.608e+00 -1.060000 -0.591504 13.760238 -3.656910 0.095507 -0.518189 0.115960 0.847368 
"#,
    ),
    (
        "9 15 15 -P 2.5 0.25",
        r#"
# gendaylit 9 15 15 -P 2.5 0.25
# Local solar time: 14.94
# Solar altitude and azimuth: 36.2 59.5
# epsilon, delta, atmospheric precipitable water content : 2.5000 0.2500 2.0000 

void light solar
0
0
3 4.331e+06 4.331e+06 4.331e+06

solar source sun
0
0
4 -0.695332 -0.409441 0.590653 0.533000

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 3.441e+01 1.788e+01 -1.014070 -0.647770 12.829414 -3.200748 0.028348 -0.695332 -0.409441 0.590653 
"#,
    ),
    (
        "1 10 11 -E 300 -a 52.5 -o -13.4 -m -15",
        r#"
# gendaylit 1 10 11 -E 300 -a 52.5 -o -13.4 -m -15
# erbs_s0, erbs_kt, irr_dir_h, irr_diff: 335.962 0.893 250.500 49.500
# WARNING: the -E option is only recommended for a rough estimation!
# Local solar time: 10.77
# Solar altitude and azimuth: 13.7 -17.6
# epsilon, delta, atmospheric precipitable water content : 7.1679 0.1448 2.0000 

void light solar
0
0
3 7.623e+06 7.623e+06 7.623e+06

solar source sun
0
0
4 0.293621 -0.925950 0.237495 0.533000

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 3.763e+01 1.103e+01 -0.880635 -0.057964 15.758604 -4.638534 1.022192 0.293621 -0.925950 0.237495 
"#,
    ),
    (
        "12 21 20 -W 0 0",
        r#"
# gendaylit 12 21 20 -W 0 0
# Local solar time: 19.91
# Solar altitude and azimuth: -36.3 86.8

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 0.00 0.00  0.000 0.000 0.000 0.000 0.000  -0.805160 -0.044797 -0.591363 
"#,
    ),
    (
        "-ang 30 20 -W 500 150",
        r#"
# gendaylit -ang 30 20 -W 500 150
# Local solar time: 0.00
# Solar altitude and azimuth: 30.0 20.0
# epsilon, delta, atmospheric precipitable water content : 2.5183 0.2113 2.0000 

void light solar
0
0
3 3.796e+06 3.796e+06 3.796e+06

solar source sun
0
0
4 -0.296198 -0.813798 0.500000 0.533000

void brightfunc skyfunc
2 skybright perezlum.cal
0
10 3.430e+01 1.297e+01 -0.987219 -0.447196 13.051906 -3.277422 0.040928 -0.296198 -0.813798 0.500000 
"#,
    ),
];

#[test]
fn gensky_matches_radiance() {
    for (args, expected) in GENSKY {
        let ours = gensky(&words(args)).unwrap_or_else(|e| panic!("gensky {args}: {e}"));
        assert_matches_radiance(&format!("gensky {args}"), &ours, expected);
    }
}

#[test]
fn gendaylit_matches_radiance() {
    for (args, expected) in GENDAYLIT {
        let ours = gendaylit(&words(args)).unwrap_or_else(|e| panic!("gendaylit {args}: {e}"));
        assert_matches_radiance(&format!("gendaylit {args}"), &ours, expected);
    }
}

#[test]
fn bad_arguments_name_the_problem() {
    let e = gensky(&words("13 1 12")).unwrap_err();
    assert!(e.starts_with("gensky: bad month '13'"), "{e}");
    let e = gendaylit(&words("6 21 25 -W 1 1")).unwrap_err();
    assert!(e.starts_with("gendaylit: bad hour '25'"), "{e}");
    let e = gendaylit(&words("6 21 12 -W 800")).unwrap_err();
    assert!(e.contains("-W needs a value"), "{e}");
    let e = gendaylit(&words("6 21 12 -W 800 100 -O 5")).unwrap_err();
    assert!(e.contains("Wrong output specification"), "{e}");
}

#[test]
fn cie_overcast_integrates_to_seven_ninths_pi_zenith() {
    let text = gensky(&words("3 21 12 -c -a 40 -o 105 -m 105")).unwrap();
    let f = skyfunc_of(&text);
    let SkyFunc::Skybright {
        sky_type: 2,
        zenith,
        ..
    } = f
    else {
        panic!("{f:?}")
    };
    // L_z = (8.6 sin(49.6 deg) + 0.123) kcd/m² / 203 lm/W.
    assert!((zenith - 32.85).abs() < 0.01, "zenith {zenith}");
    // Horizontal irradiance of (1 + 2 cos t)/3: 7 pi / 9 L_z = 80.27 W/m²;
    // the horizon blend with the ground changes it by well under 0.5%.
    let e = horizontal_integral(&f);
    assert!(
        (e - 7.0 * PI / 9.0 * zenith).abs() < 0.005 * e,
        "integral {e}"
    );
}

#[test]
fn every_gensky_sky_integrates_to_its_ground_ambient_level() {
    // gensky's "Ground ambient level" is its fitted horizontal sky
    // irradiance over pi; our evaluation of its own output must agree with
    // that fit (observed: within 1.7%, worst for the intermediate sky).
    for (args, expected) in GENSKY {
        let ambient = comment_value(expected, "# Ground ambient level:");
        if ambient == 0.0 {
            continue; // sun below the horizon: a black sky
        }
        let e = horizontal_integral(&skyfunc_of(expected));
        assert!(
            (e - PI * ambient).abs() < 0.02 * e,
            "gensky {args}: integral {e} vs pi*{ambient}"
        );
    }
}

#[test]
fn perez_sky_integrates_to_the_given_diffuse_irradiance() {
    // -O 1: solar watts, so the sky integrates to the diffuse horizontal
    // irradiance given; gendaylit's 145-patch normalisation is accurate to a
    // few percent (observed: within 2%).
    for (args, diffuse) in [
        ("6 21 12 -G 600 100 -O 1 -s", 100.0),
        ("-ang 30 20 -W 500 150 -O 1", 150.0),
        ("3 21 9 -W 300 200 -a 40 -o 105 -m 105 -O 1", 200.0),
    ] {
        let text = gendaylit(&words(args)).unwrap();
        let e = horizontal_integral(&skyfunc_of(&text));
        assert!(
            (e - diffuse).abs() < 0.03 * diffuse,
            "gendaylit {args}: integral {e}"
        );
    }
}
