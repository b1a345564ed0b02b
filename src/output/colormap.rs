//! A perceptually uniform colormap (matplotlib's viridis) for false-colour
//! images of scalar data such as arrival time or photon density.
//! The table holds viridis at t = 0, 1/32, ..., 1 (sRGB, 8 bits), linearly
//! interpolated in between; that differs from the full 256-entry table by
//! less than 2 levels per channel.

#[rustfmt::skip]
const VIRIDIS: [[u8; 3]; 33] = [
    [68, 1, 84], [71, 13, 96], [72, 24, 106], [72, 35, 116], [71, 45, 123], [69, 54, 129],
    [66, 64, 134], [63, 73, 137], [59, 82, 139], [55, 90, 141], [51, 99, 141], [47, 106, 142],
    [44, 114, 142], [41, 122, 142], [38, 129, 142], [35, 137, 142], [33, 144, 140], [31, 152, 139],
    [31, 159, 136], [33, 166, 133], [40, 174, 128], [49, 181, 123], [62, 188, 116], [76, 194, 108],
    [93, 201, 99], [110, 206, 88], [130, 211, 76], [150, 216, 63], [171, 220, 50], [192, 223, 36],
    [213, 226, 26], [234, 229, 26], [253, 231, 37],
];

/// Viridis colour of `t` in [0, 1] (clamped; NaN gives the colour of 0).
pub fn colormap(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let p = t * (VIRIDIS.len() - 1) as f32;
    let i = (p as usize).min(VIRIDIS.len() - 2);
    let f = p - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|k| (a[k] as f32 + (b[k] as f32 - a[k] as f32) * f + 0.5) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_matplotlib_viridis() {
        // matplotlib.colormaps['viridis'] interpolated at these t (x255).
        let reference: [(f32, [f32; 3]); 7] = [
            (0.0, [68.1, 1.2, 84.0]),
            (0.1, [72.0, 36.6, 117.2]),
            (0.33, [49.0, 103.0, 141.7]),
            (0.5, [32.7, 144.1, 140.5]),
            (0.77, [103.8, 204.3, 92.0]),
            (0.95, [221.5, 227.0, 24.4]),
            (1.0, [253.3, 231.1, 36.7]),
        ];
        for (t, want) in reference {
            let got = colormap(t);
            for k in 0..3 {
                assert!(
                    (got[k] as f32 - want[k]).abs() < 2.0,
                    "t={t}: {got:?} vs {want:?}"
                );
            }
        }
        assert_eq!(colormap(-1.0), colormap(0.0));
        assert_eq!(colormap(7.0), colormap(1.0));
        assert_eq!(colormap(f32::NAN), colormap(0.0));
    }
}
