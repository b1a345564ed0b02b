//! Tone mapping of radiometric RGB to 8-bit sRGB for PNG previews.
//!
//! [`to_srgb8`] multiplies by an exposure, clamps to [0, 1] and applies the
//! sRGB transfer curve; there is no other curve, so a PNG pixel is a
//! faithful (if clipped) picture of `exposure * value`.
//! [`auto_exposure`] picks that exposure from the image's luminance,
//! computed with Radiance's weights (`bright()`: 0.265, 0.670, 0.065).

/// Radiance's RGB luminance weights (`CIE_rf`, `CIE_gf`, `CIE_bf`).
pub const LUMINANCE_WEIGHTS: [f32; 3] = [0.265_074_13, 0.670_114_6, 0.064_811_24];

/// Luminance-like brightness of an RGB value, as Radiance's `bright()`.
pub fn luminance(c: [f32; 3]) -> f32 {
    LUMINANCE_WEIGHTS[0] * c[0] + LUMINANCE_WEIGHTS[1] * c[1] + LUMINANCE_WEIGHTS[2] * c[2]
}

/// The sRGB transfer function of a linear value in [0, 1].
pub fn srgb_encode(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// `exposure * pixel`, clamped and sRGB-encoded to 8 bits (NaN -> 0).
pub fn to_srgb8(pixels: &[[f32; 3]], exposure: f32) -> Vec<[u8; 3]> {
    let enc = |v: f32| {
        let v = (v * exposure).clamp(0.0, 1.0); // NaN stays NaN here
        if v.is_nan() {
            0
        } else {
            (srgb_encode(v) * 255.0 + 0.5) as u8
        }
    };
    pixels
        .iter()
        .map(|p| [enc(p[0]), enc(p[1]), enc(p[2])])
        .collect()
}

/// Exposure that maps the 99th percentile of the luminance of the lit
/// (positive, finite) pixels to 0.8, so that only the brightest 1% (light
/// sources, caustics) clip. Only lit pixels count because a transient frame
/// is often mostly black before the light arrives, which would make a
/// mean-log or all-pixel percentile meaningless. Returns 1 for a black image.
pub fn auto_exposure(pixels: &[[f32; 3]]) -> f32 {
    let mut lum: Vec<f32> = pixels
        .iter()
        .map(|&p| luminance(p))
        .filter(|l| l.is_finite() && *l > 0.0)
        .collect();
    if lum.is_empty() {
        return 1.0;
    }
    let k = ((lum.len() - 1) as f64 * 0.99).round() as usize;
    let (_, p99, _) = lum.select_nth_unstable_by(k, f32::total_cmp);
    let e = 0.8 / *p99;
    if e.is_finite() {
        e
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_reference_values() {
        // sRGB of 0.5 is 0.7354 -> 188; 0.0031308 is the linear/power knee.
        let px = [[0.5, 1.0, 0.0], [2.0, -1.0, f32::NAN], [0.25, 0.001, 0.05]];
        let out = to_srgb8(&px, 1.0);
        assert_eq!(out[0], [188, 255, 0]);
        assert_eq!(out[1], [255, 0, 0]);
        // 0.25 -> 0.5371 -> 137; 0.001 -> 0.01292 -> 3; 0.05 -> 0.2478 -> 63
        assert_eq!(out[2], [137, 3, 63]);
        assert_eq!(
            to_srgb8(&[[0.25, 0.5, 0.125]], 2.0)[0],
            to_srgb8(&[[0.5, 1.0, 0.25]], 1.0)[0]
        );
    }

    #[test]
    fn luminance_weights_sum_to_one() {
        assert!((luminance([1.0, 1.0, 1.0]) - 1.0).abs() < 1e-6);
        assert!((luminance([0.0, 1.0, 0.0]) - 0.670_114_6).abs() < 1e-7);
    }

    #[test]
    fn auto_exposure_ignores_black_and_the_brightest_percent() {
        // 1000 grey pixels of luminance 2, 5 very bright ones, 10000 black.
        let mut px = vec![[2.0f32; 3]; 1000];
        px.extend(vec![[1e6f32; 3]; 5]);
        px.extend(vec![[0.0f32; 3]; 10_000]);
        let e = auto_exposure(&px);
        assert!((e - 0.4).abs() < 1e-4, "{e}");
        assert_eq!(auto_exposure(&[[0.0; 3]; 4]), 1.0);
        assert_eq!(auto_exposure(&[]), 1.0);
    }
}
