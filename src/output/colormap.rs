//! The perceptually uniform colormap (viridis, from the `colorous` crate's
//! port of d3-scale-chromatic) for false-colour images of scalar data such
//! as arrival time or photon density, and for point clouds.

/// Viridis colour of `t` in [0, 1] (clamped; NaN gives the colour of 0).
pub fn colormap(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    colorous::VIRIDIS.eval_continuous(t as f64).into_array()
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
