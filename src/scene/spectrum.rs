//! Radiance 6.0a's spectral primitives as the RGB colour factor they give
//! in its default RGB mode (3 channels, `WLPART` = 780 588 480 380 nm):
//! `convertscolorcol` of src/common/spec_rgb.c with the CIE 1931 tables,
//! the XYZ to RGB matrix of the nominal primaries (color.h) and the gamut
//! clip of `cie_rgb`, and the sampling of src/rt/p_data.c and p_func.c.
//!
//! ```text
//! mod spectrum id  0  0  5+ nmA nmB s1 s2 s3 ..     samples at nmA .. nmB
//! mod specfile id  1 datafile  0  0                 a 1-D file over wavelength
//! mod specdata id  4+ sfunc datafile vfname v0 .. xf  0  n A1 ..
//!                                                    (N+1)-D, last axis wavelength
//! mod specfunc id  2+ sfunc filename xf  0  2+ nmA nmB A3 ..
//! ```
//! A spectrum is converted through the XYZ integrals of its samples
//! (each sample covers the interval around its wavelength), and the
//! result is clipped to non-negative RGB towards grey of the same Y, as
//! Radiance does. Spectra of exactly 3 samples over a decreasing range
//! are taken as RGB (Radiance's "not really a spectrum" case).
//!
//! Where Radiance reads uninitialised memory (a spectrum so coarse that
//! fewer than 3 visible bands result, e.g. `spectrum 5 380 780 1 1 1`),
//! slowlight uses 3 bands. `specfile` of a file with explicit wavelength
//! points reproduces Radiance 6.0a: it samples 2n points but converts only
//! the first n, over the whole range. `specpict` (hyperspectral pictures)
//! uses the same conversion ([`specpict_rgb`]).

use super::data::{Axis, DataArray};

/// Radiance's `MAXCSAMP`.
pub const MAX_SAMPLES: usize = 24;
/// The longest wavelength axis of a `specdata` file slowlight takes (its
/// samples are kept on the stack at each hit).
pub const MAX_SPECDATA_POINTS: usize = 256;
/// Radiance's `WLPART`: the RGB mode's range and band limits in nm.
const WLPART: [f32; 4] = [780.0, 588.0, 480.0, 380.0];

// CIE 1931 2° observer, cumulative, scaled to 65535 (spec_rgb.c).
const CIE_X_WLMIN: i32 = 362;
const CIE_X_WLMAX: i32 = 774;
#[rustfmt::skip]
const CIE_X_CUMUL: [u16; 413] = [
0,1,1,1,1,1,1,2,2,2,3,3,3,4,5,5,6,7,8,9,10,11,12,14,16,18,20,23,26,29,
33,37,41,47,53,60,68,77,86,97,108,121,135,151,170,190,214,241,271,304,
342,385,432,486,545,612,686,768,860,961,1073,1195,1326,1467,1618,
1776,1943,2117,2298,2485,2677,2875,3076,3281,3489,3700,3912,4125,4340,4555,
4769,4983,5197,5409,5620,5830,6038,6244,6448,6651,6851,7049,7245,7437,
7627,7813,7995,8173,8347,8517,8682,8842,8996,9143,9284,9418,9545,9665,
9778,9884,9984,10077,10164,10245,10321,10390,10454,10513,10566,10615,
10659,10698,10734,10766,10794,10819,10842,10861,10879,10893,10906,10917,
10926,10933,10939,10944,10948,10951,10953,10955,10957,10958,10960,10961,
10964,10967,10971,10977,10984,10994,11006,11020,11038,11060,11085,11114,
11148,11187,11231,11280,11335,11396,11464,11537,11618,11705,11799,11901,
12010,12126,12249,12380,12518,12664,12818,12980,13150,13328,13515,13709,
13913,14124,14345,14574,14813,15060,15317,15582,15858,16142,16437,16741,
17055,17379,17713,18057,18412,18776,19151,19536,19931,20337,20753,21180,
21616,22063,22520,22988,23465,23953,24450,24957,25474,26000,26535,27080,
27633,28195,28765,29343,29929,30522,31122,31729,32342,32961,33585,34215,
34849,35487,36129,36775,37423,38073,38724,39375,40027,40679,41329,41978,
42625,43270,43911,44548,45181,45808,46429,47044,47652,48253,48845,49430,
50005,50571,51128,51674,52209,52733,53245,53745,54232,54706,55167,55614,
56048,56468,56876,57269,57651,58019,58376,58720,59052,59373,59681,59979,
60265,60539,60803,61056,61298,61529,61750,61962,62163,62355,62538,62712,
62877,63034,63183,63325,63459,63586,63706,63820,63927,64028,64123,64213,
64297,64376,64451,64520,64586,64647,64704,64758,64808,64855,64899,64941,
64980,65016,65051,65083,65114,65143,65169,65194,65218,65240,65260,65278,
65296,65312,65327,65341,65354,65366,65377,65387,65397,65406,65415,65423,
65430,65437,65444,65450,65455,65461,65466,65470,65475,65479,65483,65486,
65489,65493,65495,65498,65501,65503,65505,65507,65509,65511,65513,65514,
65516,65517,65518,65519,65520,65521,65522,65523,65524,65525,65526,65526,
65527,65527,65528,65528,65529,65529,65530,65530,65530,65531,65531,65531,
65532,65532,65532,65532,65532,65533,65533,65533,65533,65533,65533,65533,
65533,65534,65534,65534,65534,65534,65534,65534,65534,65534,65534,65534,
65534,65534,65534,65534,65535,
];
const CIE_Y_WLMIN: i32 = 386;
const CIE_Y_WLMAX: i32 = 760;
#[rustfmt::skip]
const CIE_Y_CUMUL: [u16; 375] = [
0,1,1,1,1,1,1,1,1,1,2,2,2,2,2,3,3,3,4,4,5,5,6,7,8,8,10,11,12,14,
15,17,19,22,25,28,31,35,40,45,50,56,63,70,78,86,95,105,115,126,
138,150,164,178,193,208,225,242,260,280,300,321,343,367,391,
417,443,472,501,532,564,598,633,670,708,748,790,833,879,926,
975,1027,1080,1136,1194,1255,1318,1384,1453,1525,1601,1679,1761,
1846,1935,2027,2123,2223,2327,2435,2548,2665,2787,2915,3048,3187,
3332,3484,3643,3808,3981,4162,4352,4550,4757,4975,5203,5442,5691,
5952,6225,6509,6805,7114,7435,7769,8116,8476,8849,9235,9634,10045,
10469,10904,11351,11808,12275,12752,13239,13734,14239,14752,15273,
15801,16337,16880,17429,17984,18546,19112,19684,20260,20841,21426,
22015,22608,23203,23802,24403,25007,25612,26220,26828,27439,28050,
28662,29275,29888,30501,31114,31727,32340,32951,33561,34170,34777,
35382,35985,36585,37182,37777,38368,38955,39539,40119,40695,41266,
41832,42393,42950,43501,44046,44586,45119,45646,46167,46682,47189,
47690,48183,48670,49149,49621,50085,50542,50991,51432,51866,52293,
52711,53122,53524,53919,54306,54685,55057,55420,55775,56123,56463,
56795,57119,57435,57743,58044,58337,58623,58901,59172,59435,59691,
59939,60180,60414,60640,60859,61070,61274,61471,61661,61844,62019,
62188,62351,62507,62657,62802,62940,63073,63201,63323,63441,63553,
63660,63763,63861,63954,64043,64128,64208,64285,64358,64427,64493,
64555,64614,64670,64723,64773,64820,64865,64907,64947,64984,65019,
65052,65083,65113,65140,65166,65190,65212,65233,65253,65271,65288,
65304,65319,65334,65347,65360,65371,65383,65393,65403,65412,65420,
65428,65435,65442,65449,65454,65460,65465,65470,65474,65478,65482,
65485,65488,65492,65494,65497,65500,65502,65504,65506,65508,65510,
65512,65513,65515,65516,65517,65519,65520,65521,65522,65523,65523,
65524,65525,65526,65526,65527,65527,65528,65528,65529,65529,65530,
65530,65530,65531,65531,65531,65532,65532,65532,65532,65532,65533,
65533,65533,65533,65533,65533,65533,65534,65534,65534,65534,65534,
65534,65534,65534,65534,65534,65534,65534,65534,65534,65534,65534,65535,
];
const CIE_Z_WLMIN: i32 = 359;
const CIE_Z_WLMAX: i32 = 624;
#[rustfmt::skip]
const CIE_Z_CUMUL: [u16; 266] = [
0,1,1,2,2,3,4,5,6,7,8,9,11,12,14,16,19,22,25,28,32,37,41,47,52,59,66,75,84,
95,107,121,136,154,173,196,221,250,283,321,362,408,458,512,573,640,717,804,
903,1015,1142,1285,1446,1627,1830,2058,2313,2598,2917,3272,3668,4108,4597,
5135,5723,6360,7044,7773,8544,9356,10205,11090,12006,12952,13923,14918,
15934,16967,18016,19076,20148,21227,22312,23401,24492,25585,26678,27771,
28861,29950,31037,32121,33202,34281,35355,36424,37487,38542,39588,40624,
41647,42657,43652,44631,45590,46527,47438,48321,49173,49993,50783,51542,
52270,52968,53636,54275,54885,55465,56018,56543,57042,57514,57961,58384,
58784,59162,59519,59856,60175,60477,60762,61032,61287,61529,61757,61974,
62179,62374,62559,62734,62901,63059,63211,63355,63492,63622,63745,63862,
63971,64075,64172,64263,64347,64427,64500,64569,64632,64692,64747,64798,
64846,64891,64933,64973,65010,65045,65078,65109,65139,65166,65192,65216,
65239,65260,65280,65298,65315,65331,65345,65359,65371,65383,65393,65403,
65412,65420,65428,65435,65441,65447,65452,65457,65462,65466,65470,65473,
65476,65479,65482,65485,65487,65489,65491,65493,65495,65497,65498,65500,
65501,65503,65504,65505,65506,65508,65509,65510,65511,65512,65513,65514,
65515,65516,65517,65518,65519,65520,65520,65521,65522,65523,65523,65524,
65525,65525,65526,65527,65527,65528,65528,65529,65529,65530,65530,65531,
65531,65531,65532,65532,65532,65532,65533,65533,65533,65533,65533,65533,
65534,65534,65534,65534,65534,65534,65534,65534,65534,65535,
];

/// Radiance's `xyz2rgbmat` for the nominal primaries and equal-energy
/// white, computed in double and stored in float as color.h does.
fn xyz2rgb() -> [[f32; 3]; 3] {
    let (xr, yr, xg, yg, xb, yb) = (0.640f64, 0.330, 0.290, 0.600, 0.150, 0.060);
    let (xw, yw) = (1.0 / 3.0, 1.0 / 3.0);
    let crd = (1.0 / yw) * (xw * (yg - yb) - yw * (xg - xb) + xg * yb - xb * yg);
    let cgd = (1.0 / yw) * (xw * (yb - yr) - yw * (xb - xr) - xr * yb + xb * yr);
    let cbd = (1.0 / yw) * (xw * (yr - yg) - yw * (xr - xg) + xr * yg - xg * yr);
    [
        [
            ((yg - yb - xb * yg + yb * xg) / crd) as f32,
            ((xb - xg - xb * yg + xg * yb) / crd) as f32,
            ((xg * yb - xb * yg) / crd) as f32,
        ],
        [
            ((yb - yr - yb * xr + yr * xb) / cgd) as f32,
            ((xr - xb - xr * yb + xb * yr) / cgd) as f32,
            ((xb * yr - xr * yb) / cgd) as f32,
        ],
        [
            ((yr - yg - yr * xg + yg * xr) / cbd) as f32,
            ((xg - xr - xg * yr + xr * yg) / cbd) as f32,
            ((xr * yg - xg * yr) / cbd) as f32,
        ],
    ]
}

/// spec_rgb.c's `spec_dot`: samples `scol` (longest wavelength first) over
/// `wlpt[0]` down to `wlpt[3]` against one cumulative observer table.
fn spec_dot(scol: &[f32], wlpt: [f32; 4], cumul: &[u16], wlmin: i32, wlmax: i32) -> f64 {
    let ncs = scol.len();
    let wlstp = (wlpt[0] - wlpt[3]) as f64 / ncs as f64;
    let at = |wl: i32| cumul[(wl - wlmin).clamp(0, cumul.len() as i32 - 1) as usize] as i32;
    let mut wl1 = wlpt[3] as i32;
    let mut n = 0usize;
    let mut sum = 0.0f64;
    if wl1 < wlmin {
        n += ((wlmin - wl1) as f64 / wlstp) as usize;
        wl1 = wlmin;
    } else if wl1 >= wlmax {
        return 0.0;
    }
    while n < ncs {
        let wl0 = wl1;
        wl1 = if ncs == 3 { wlpt[2 - n] as i32 } else { (wlpt[3] as f64 + (n + 1) as f64 * wlstp) as i32 };
        if wl1 >= wlmax {
            sum += ((65535 - at(wl0)) as f32 * scol[ncs - 1 - n]) as f64;
            break;
        }
        sum += ((at(wl1) - at(wl0)) as f32 * scol[ncs - 1 - n]) as f64;
        n += 1;
    }
    sum * (1.0 / 65535.0)
}

/// `scolor2rgb`: a spectrum over `wlpt` to RGB (3 samples are RGB already).
fn scolor2rgb(scol: &[f32], wlpt: [f32; 4]) -> [f32; 3] {
    if scol.len() == 3 {
        return [scol[0], scol[1], scol[2]];
    }
    let xyz = [
        spec_dot(scol, wlpt, &CIE_X_CUMUL, CIE_X_WLMIN, CIE_X_WLMAX) as f32,
        spec_dot(scol, wlpt, &CIE_Y_CUMUL, CIE_Y_WLMIN, CIE_Y_WLMAX) as f32,
        spec_dot(scol, wlpt, &CIE_Z_CUMUL, CIE_Z_WLMIN, CIE_Z_WLMAX) as f32,
    ];
    let m = xyz2rgb();
    let mut rgb = [0f32; 3];
    for (c, row) in rgb.iter_mut().zip(m) {
        *c = row[0] * xyz[0] + row[1] * xyz[1] + row[2] * xyz[2];
    }
    clip_lower(&mut rgb, xyz[1] as f64);
    rgb
}

/// `clipgamut(…, CGAMUT_LOWER, black, white)`: negative brightness is
/// black; negative channels are desaturated towards grey of the same Y.
fn clip_lower(col: &mut [f32; 3], brt: f64) {
    if brt < 0.0 {
        *col = [0.0; 3];
        return;
    }
    let grey = brt as f32;
    let mut vv = 1.0f64;
    let mut clip = false;
    for &c in col.iter() {
        if c < 0.0 {
            // Float operands, so float arithmetic (as in C).
            let v = ((0.0 - grey) / (c - grey)) as f64;
            vv = vv.min(v);
            clip = true;
        }
    }
    if clip {
        for c in col.iter_mut() {
            *c = (vv * *c as f64 + (1.0 - vv) * grey as f64) as f32;
        }
    }
}

/// color.c's `convertscolor` into `dst` (longest wavelength first) over
/// `dwl0` > `dwl1`, from `src` over `swl0` to `swl1` (either order),
/// averaging over overlaps and zero outside the source.
fn convertscolor(dst: &mut [f32], dwl0: f64, dwl1: f64, src: &[f32], mut swl0: f64, swl1: f64) {
    let (dnc, snc) = (dst.len(), src.len());
    let sdir: i64 = if swl0 < swl1 { -1 } else { 1 };
    let sstp = (swl1 - swl0) / snc as f64;
    let dstp = (dwl1 - dwl0) / dnc as f64;
    let rdstp = 1.0 / dstp;
    if dnc == snc && (dwl0 - swl0) * (dwl0 - swl0) + (dwl1 - swl1) * (dwl1 - swl1) <= 0.5 {
        dst.copy_from_slice(src);
        return;
    }
    dst.fill(0.0);
    let (mut si, mut ssi, mut di): (i64, i64, i64);
    let mut wl;
    if (if sdir > 0 { swl0 } else { swl1 }) <= dwl0 {
        if sdir > 0 {
            wl = swl0;
            ssi = 0;
        } else {
            wl = swl1;
            ssi = snc as i64 - 1;
        }
        si = 0;
        di = ((wl - dwl0) * rdstp) as i64;
    } else {
        wl = dwl0;
        if sdir > 0 {
            si = ((wl - swl0) / sstp) as i64;
            ssi = si;
        } else {
            si = ((wl - swl1) / -sstp) as i64;
            ssi = snc as i64 - 1 - si;
        }
        di = 0;
    }
    if sdir < 0 {
        swl0 += sstp;
    }
    while si < snc as i64 && di < dnc as i64 {
        let s = src[ssi.clamp(0, snc as i64 - 1) as usize] as f64;
        if swl0 + (ssi + sdir) as f64 * sstp < dwl0 + (di + 1) as f64 * dstp {
            let intvl = dwl0 + (di + 1) as f64 * dstp - wl;
            dst[di as usize] = (dst[di as usize] as f64 + s * intvl * rdstp) as f32;
            di += 1;
            wl += intvl;
        } else {
            let intvl = swl0 + (ssi + sdir) as f64 * sstp - wl;
            dst[di as usize] = (dst[di as usize] as f64 + s * intvl * rdstp) as f32;
            ssi += sdir;
            si += 1;
            wl += intvl;
        }
    }
}

/// Radiance's `convertscolorcol` in RGB mode: `src` evenly covers the
/// interval from `swl0` to `swl1` (sample 0 at the `swl0` end), to RGB.
pub fn convert_to_rgb(src: &[f32], swl0: f64, swl1: f64) -> [f32; 3] {
    if src.is_empty() {
        return [0.0; 3];
    }
    if src.len() <= MAX_SAMPLES && swl0 > swl1 {
        return scolor2rgb(src, [swl0 as f32, WLPART[1], WLPART[2], swl1 as f32]);
    }
    let span = (WLPART[0] - WLPART[3]) * src.len() as f32;
    // Radiance leaves fewer than 3 bands uninitialised; 3 is the sense of it.
    let dnc = ((span as f64 / (swl0 - swl1).abs() + 0.99) as usize).clamp(3, MAX_SAMPLES);
    let mut dcol = [0f32; MAX_SAMPLES];
    convertscolor(&mut dcol[..dnc], WLPART[0] as f64, WLPART[3] as f64, src, swl0, swl1);
    scolor2rgb(&dcol[..dnc], WLPART)
}

/// The `spectrum` primitive: samples at evenly spaced wavelengths from
/// `wl_a` to `wl_b` (nm; either order), each covering the interval around
/// it, as RGB.
pub fn spectrum_to_rgb(wl_a: f64, wl_b: f64, samples: &[f64]) -> [f32; 3] {
    let src: Vec<f32> = samples.iter().map(|&s| s as f32).collect();
    let hstep = 0.5 * (wl_b - wl_a) / (samples.len() as f64 - 1.0);
    convert_to_rgb(&src, wl_a - hstep, wl_b + hstep)
}

/// The `spectrum` primitive from its real arguments `nmA nmB s1 s2 s3 ..`.
pub fn spectrum_args(reals: &[f64]) -> Result<[f32; 3], String> {
    if reals.len() < 5 {
        return Err(format!("spectrum needs 5 or more reals (nmA nmB and 3 or more samples), got {}", reals.len()));
    }
    Ok(spectrum_to_rgb(reals[0], reals[1], &reals[2..]))
}

/// The `specfile` primitive: a 1-D data file over wavelength.
pub fn specfile_rgb(d: &DataArray) -> Result<[f32; 3], String> {
    if d.dims() != 1 {
        return Err(format!("{}: a specfile's data must be 1-dimensional, it has {} dimensions", d.name(), d.dims()));
    }
    let a = &d.axes()[0];
    // Radiance samples twice as finely for explicit points, then converts
    // only the first ne samples (p_data.c, 6.0a).
    let n = if a.points.is_none() { a.ne } else { 2 * a.ne };
    let step = a.siz as f64 / (n as f64 - 1.0);
    let src: Vec<f32> = (0..n).map(|k| d.value(&[a.org as f64 + k as f64 * step]) as f32).collect();
    Ok(convert_to_rgb(&src[..a.ne], a.org as f64 - 0.5 * step, a.org as f64 + a.siz as f64 + 0.5 * step))
}

/// The `specdata` primitive at one point: `vector` holds the data along
/// the wavelength axis `axis` (from [`DataArray::vector`], zeroed before);
/// `f(value, wavelength)` is the primitive's function; `samples` is
/// scratch of `axis.ne` entries (so that a hit allocates nothing).
pub fn specdata_rgb(axis: &Axis, vector: &[f32], samples: &mut [f32], mut f: impl FnMut(f64, f64) -> f64) -> [f32; 3] {
    let step = axis.siz as f64 / (axis.ne as f64 - 1.0);
    for (i, s) in samples.iter_mut().enumerate() {
        let wl = axis.org as f64 + i as f64 * step;
        *s = f(crate::scene::data::interp_1d(axis, vector, wl), wl) as f32;
    }
    convert_to_rgb(samples, axis.org as f64 - 0.5 * step, axis.org as f64 + axis.siz as f64 + 0.5 * step)
}

/// The `specpict` primitive at one point: `vector` holds the picture's
/// spectrum there (from [`DataArray::vector`] of
/// [`crate::scene::picture::read_spectral`]) along `axis`;
/// `f(value, wavelength)` is the primitive's function; `samples` is
/// scratch of `axis.ne` entries.
pub fn specpict_rgb(axis: &Axis, vector: &[f32], samples: &mut [f32], mut f: impl FnMut(f64, f64) -> f64) -> [f32; 3] {
    let step = axis.siz as f64 / (axis.ne as f64 - 1.0);
    for (i, s) in samples.iter_mut().enumerate() {
        *s = f(vector[i] as f64, axis.org as f64 + i as f64 * step) as f32;
    }
    convert_to_rgb(samples, axis.org as f64 - 0.5 * step, axis.org as f64 + axis.siz as f64 + 0.5 * step)
}

/// Where `specfunc` samples its function between `wl_a` and `wl_b`:
/// `(wlmin, wlmax, step, count)`, sample k (from 0, the longest first) at
/// `wlmax - (k + 1/2) step`, jittered by up to ±0.45 step; `None` if the
/// range misses 380–780 nm.
pub fn specfunc_sampling(wl_a: f64, wl_b: f64) -> Option<(f64, f64, f64, usize)> {
    let (mut lo, mut hi) = if wl_a < wl_b { (wl_a, wl_b) } else { (wl_b, wl_a) };
    lo = lo.max(WLPART[3] as f64);
    hi = hi.min(WLPART[0] as f64);
    if lo >= hi {
        return None;
    }
    let min_step = 0.25 / 3.0 * (WLPART[0] - WLPART[3]) as f64;
    let step = ((hi - lo) / MAX_SAMPLES as f64).max(min_step);
    let n = ((hi - lo) / step + 0.1) as usize;
    Some((lo, hi, step, n))
}

/// The `specfunc` primitive: `f(wavelength)` sampled as
/// [`specfunc_sampling`] says, `jitter()` giving numbers in [0, 1)
/// (Radiance's `frandom`), as RGB. `None` as for [`specfunc_sampling`].
pub fn specfunc_rgb(wl_a: f64, wl_b: f64, mut f: impl FnMut(f64) -> f64, mut jitter: impl FnMut() -> f64) -> Option<[f32; 3]> {
    let (lo, hi, step, n) = specfunc_sampling(wl_a, wl_b)?;
    let mut s = [0f32; MAX_SAMPLES];
    let mut wl = hi - 0.5 * step;
    for k in (0..n).rev() {
        s[k] = f(wl + 0.9 * (0.5 - jitter()) * step) as f32;
        wl -= step;
    }
    Some(convert_to_rgb(&s[..n], lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::data::reference::{close, reference};
    use std::path::Path;

    fn rgb(c: [f32; 3]) -> [f64; 3] {
        c.map(|v| v as f64)
    }

    fn want(case: &str) -> [f64; 3] {
        reference(case)[0].2
    }

    /// The reals of a case's first primitive.
    fn reals(case: &str) -> Vec<f64> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data");
        let rad = std::fs::read_to_string(dir.join(format!("{case}.rad"))).unwrap();
        let w: Vec<&str> = rad.split_whitespace().collect();
        let ns: usize = w[3].parse().unwrap();
        let nr: usize = w[5 + ns].parse().unwrap();
        w[6 + ns..6 + ns + nr].iter().map(|s| s.parse().unwrap()).collect()
    }

    #[test]
    fn spectrum_matches_rtrace() {
        for case in ["spec_flat", "spec_ramp", "spec_narrow", "spec_down", "spec_wide", "spec_three"] {
            let got = rgb(spectrum_args(&reals(case)).unwrap());
            assert!(close(got, want(case)), "{case}: {got:?} vs rtrace {:?}", want(case));
        }
    }

    #[test]
    fn specfile_matches_rtrace() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data");
        for (case, file) in [("specfile_even", "spec1.dat"), ("specfile_uneven", "spec2.dat")] {
            let d = DataArray::read_path(&dir.join(file)).unwrap();
            let got = rgb(specfile_rgb(&d).unwrap());
            assert!(close(got, want(case)), "{case}: {got:?} vs rtrace {:?}", want(case));
        }
    }

    #[test]
    fn specdata_matches_rtrace() {
        // specdata sd 4 noop specd.dat . Px
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pattern_data");
        let d = DataArray::read_path(&dir.join("specd.dat")).unwrap();
        let axis = d.axes()[1].clone();
        for (x, _, w) in reference("specdata") {
            let mut v = vec![0f32; axis.ne];
            d.vector(&[x], &mut v);
            let mut s = vec![0f32; axis.ne];
            let got = rgb(specdata_rgb(&axis, &v, &mut s, |v, _| v));
            assert!(close(got, w), "specdata at {x}: {got:?} vs rtrace {w:?}");
        }
    }

    #[test]
    fn specfunc_matches_rtrace_whatever_the_jitter() {
        // stepf(w) = if(w - 580, 1, 0.25) over 380 780: the step falls
        // between samples, so jitter does not change the result.
        let step = |w: f64| if w - 580.0 > 0.0 { 1.0 } else { 0.25 };
        for j in [0.0, 0.5, 0.999] {
            let got = rgb(specfunc_rgb(380.0, 780.0, step, || j).unwrap());
            assert!(close(got, want("specfunc")), "specfunc: {got:?} vs rtrace {:?}", want("specfunc"));
        }
        assert_eq!(specfunc_sampling(200.0, 300.0), None);
    }

    #[test]
    fn a_flat_spectrum_is_white() {
        let c = spectrum_to_rgb(380.0, 780.0, &[1.0; 3]);
        assert_eq!(c, [1.0; 3]);
        assert!(spectrum_args(&[400.0, 500.0, 1.0]).is_err());
    }
}
