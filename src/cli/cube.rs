//! `slowlight render … --times T0..T1:N`: the transient cube in one pass and
//! everything made from it, chosen by each output's extension:
//!
//! | output | what |
//! |---|---|
//! | `cube.npy` | float32 (H, W, T, 3) in W/sr/m²/s, with `cube.json` beside it |
//! | `frame%04d.exr`, `frame%04d.hdr` | one picture per bin |
//! | `anim.mp4` (ffmpeg), `anim.gif` | the frames as a film, fixed exposure, time burnt in |
//! | `sheet.png` | contact sheet of up to 16 frames, each labelled with its time |
//! | `peak*.png/.exr/.npy` | time of each pixel's maximum (false colour with a bar in ns, or float s) |
//! | `arrival*.png/.exr/.npy` | first-arrival time: first bin reaching 5 % of the pixel's peak |
//!
//! `--streak row=Y` also writes the x–t slice of image row Y next to the
//! first output, and `--tof 20MHz` the phase, amplitude and depth an
//! amplitude-modulated continuous-wave time-of-flight camera would report.

use super::args::{fmt_time, parse_time};
use crate::output::colorbar::false_color;
use crate::output::sheet::{burn_label, contact_sheet};
use crate::output::tonemap::{luminance, to_srgb8};
use crate::output::video::{write_gif, write_mp4};
use crate::output::{exr::write_exr_channels, npy::write_npy_f32, write_image, ImageMeta, OutputError};
use crate::render::cube::Cube;
use std::path::{Path, PathBuf};

/// Parses `T0..T1:N` (times with units, e.g. `0..15ns:300`, `1ns..4ns:60`).
pub fn parse_times(s: &str) -> Result<(f64, f64, usize), String> {
    let bad = || format!("--times: expected T0..T1:N such as 0..15ns:300, found '{s}'");
    let (range, n) = s.rsplit_once(':').ok_or_else(bad)?;
    let (a, b) = range.split_once("..").ok_or_else(bad)?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    // A unit on the end applies to a bare start: 0..15ns means 0 ns to 15 ns.
    let unit: String = b.trim().chars().rev().take_while(|c| c.is_alphabetic()).collect::<String>().chars().rev().collect();
    let a = a.trim();
    let a_full = if a.chars().last().is_some_and(|c| c.is_ascii_digit() || c == '.') { format!("{a}{unit}") } else { a.to_string() };
    let t0 = parse_time(&a_full).map_err(|e| format!("--times: {e}"))?;
    let t1 = parse_time(b.trim()).map_err(|e| format!("--times: {e}"))?;
    if !(t1 > t0) {
        return Err(format!("--times: the end ({}) must be after the start ({})", fmt_time(t1), fmt_time(t0)));
    }
    if n == 0 || n > 100_000 {
        return Err(format!("--times: the number of bins must be between 1 and 100000, found {n}"));
    }
    Ok((t0, t1, n))
}

/// What the cube's outputs share: view string, units, clock, exposure.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CubeMeta {
    pub view: String,
    pub clock: String,
    pub c: f64,
    pub n: usize,
    /// N × this for light of two or more bounces (`--late-bandwidth`).
    #[serde(default = "one")]
    pub late_factor: u32,
    /// Pixels per side of the blocks that shared that estimate (1: none).
    #[serde(default = "one")]
    pub late_block: u32,
    /// The searches' radius bound, scene units (0 in records written before it was kept).
    #[serde(default)]
    pub radius_bound: f32,
    /// Stratified eye rays per side of a pixel for direct light (`--direct-side`).
    #[serde(default = "default_direct_side")]
    pub direct_side: u32,
    /// Whether direct light came from shadow rays (else from photons, and
    /// the direct eye rays were not traced).
    #[serde(default = "default_direct_by_rays")]
    pub direct_by_rays: bool,
    pub exposure: f32,
    pub exposure_note: String,
    pub fps: f32,
}

fn one() -> u32 {
    1
}

fn default_direct_by_rays() -> bool {
    true
}

fn default_direct_side() -> u32 {
    crate::render::cube::DIRECT_SIDE
}

fn stem(p: &Path) -> String {
    p.file_stem().map(|s| s.to_string_lossy().to_lowercase()).unwrap_or_default()
}

fn ext(p: &Path) -> String {
    p.extension().map(|s| s.to_string_lossy().to_lowercase()).unwrap_or_default()
}

/// Luminance time series per pixel → (peak time, arrival time) in seconds, NaN where dark.
fn peak_and_arrival(cube: &Cube) -> (Vec<f32>, Vec<f32>) {
    let mut peak = Vec::with_capacity((cube.width * cube.height) as usize);
    let mut arrival = Vec::with_capacity(peak.capacity());
    let mut lum = vec![0.0f32; cube.bins.count];
    for y in 0..cube.height {
        for x in 0..cube.width {
            for (b, l) in lum.iter_mut().enumerate() {
                *l = luminance(cube.pixel(x, y, b));
            }
            let (imax, &vmax) = lum.iter().enumerate().fold((0, &0.0f32), |a, b| if b.1 > a.1 { b } else { a });
            if vmax > 0.0 {
                peak.push(cube.bins.centre(imax) as f32);
                let first = lum.iter().position(|&v| v >= 0.05 * vmax).unwrap_or(imax);
                arrival.push(cube.bins.centre(first) as f32);
            } else {
                peak.push(f32::NAN);
                arrival.push(f32::NAN);
            }
        }
    }
    (peak, arrival)
}

fn write_time_image(path: &Path, values: &[f32], cube: &Cube, label: &str, meta: &CubeMeta) -> anyhow::Result<()> {
    let (w, h) = (cube.width, cube.height);
    match ext(path).as_str() {
        "png" => {
            // The colour range spans the 1st to 99th percentile of the times found.
            let mut finite: Vec<f32> = values.iter().copied().filter(|v| v.is_finite()).collect();
            finite.sort_by(f32::total_cmp);
            let (lo, hi) = match finite.len() {
                0 => (cube.bins.t0 as f32, (cube.bins.t0 + cube.bins.dt * cube.bins.count as f64) as f32),
                n => (finite[n / 100], finite[(n * 99) / 100].max(finite[n / 100] + cube.bins.dt as f32)),
            };
            let (rgb, w2, h2) = false_color(values, w, h, lo, hi, &format!("{label} (ns)"), |v| format!("{:.2}", v * 1e9));
            crate::output::png::write_png(path, w2, h2, &rgb, &[("quantity", label), ("unit", "ns (colour bar)"), ("clock", &meta.clock)])?;
        }
        "exr" => write_exr_channels(path, w, h, &[("T", values)], &[("quantity", label), ("unit", "s"), ("clock", &meta.clock)])?,
        "npy" => write_npy_f32(path, &[h as usize, w as usize], values)?,
        other => anyhow::bail!("{}: {label} images can be .png, .exr or .npy, not '.{other}'", path.display()),
    }
    eprintln!("wrote {} ({label})", path.display());
    Ok(())
}

fn frame_label(cube: &Cube, bin: usize) -> String {
    format!("t = {}", fmt_time(cube.bins.centre(bin)))
}

fn tone(cube: &Cube, bin: usize, exposure: f32) -> Vec<[u8; 3]> {
    to_srgb8(&cube.frame(bin), exposure)
}

/// Whether the outputs of [`write_cube_outputs`] (and a streak or ToF
/// image, `images`) need the cube's exposure: every output but `.npy` data
/// is taken as a picture that may.
pub fn needs_exposure(outputs: &[PathBuf], images: bool) -> bool {
    images || outputs.iter().any(|p| ext(p) != "npy")
}

/// Writes every requested output of a cube.
pub fn write_cube_outputs(cube: &Cube, outputs: &[PathBuf], meta: &CubeMeta) -> anyhow::Result<()> {
    let (w, h, t) = (cube.width, cube.height, cube.bins.count);
    for out in outputs {
        let s = stem(out);
        let e = ext(out);
        if s.starts_with("peak") || s.starts_with("arrival") {
            let (peak, arrival) = peak_and_arrival(cube);
            if s.starts_with("peak") {
                write_time_image(out, &peak, cube, "time of peak", meta)?;
            } else {
                write_time_image(out, &arrival, cube, "first arrival", meta)?;
            }
            continue;
        }
        let name = out.to_string_lossy();
        if name.contains('%') {
            anyhow::ensure!(e == "exr" || e == "hdr" || e == "png", "{name}: a frame pattern must end in .exr, .hdr or .png");
            for b in 0..t {
                let path = PathBuf::from(format_pattern(&name, b).map_err(|m| anyhow::anyhow!("{name}: {m}"))?);
                let im = ImageMeta {
                    view: Some(meta.view.clone()),
                    exposure: meta.exposure,
                    attrs: vec![
                        ("TIME".into(), format!("{:e} s (bin centre; bin {:e} s to {:e} s)", cube.bins.centre(b), cube.bins.t0 + b as f64 * cube.bins.dt, cube.bins.t0 + (b + 1) as f64 * cube.bins.dt)),
                        ("QUANTITY".into(), "density (bin average)".into()),
                        ("UNIT".into(), "W/sr/m^2/s".into()),
                        ("CLOCK".into(), meta.clock.clone()),
                    ],
                };
                write_image(&path, w, h, &cube.frame(b), &im)?;
            }
            eprintln!("wrote {t} frames {name}");
            continue;
        }
        match e.as_str() {
            "npy" => {
                write_npy_f32(out, &[h as usize, w as usize, t, 3], &cube.data)?;
                let side = out.with_extension("json");
                let json = serde_json::json!({
                    "shape": [h, w, t, 3],
                    "layout": "(H, W, T, RGB), row 0 = top of the image",
                    "t0_s": cube.bins.t0,
                    "dt_s": cube.bins.dt,
                    "bins": t,
                    "bin_i_covers": "[t0 + i*dt, t0 + (i+1)*dt)",
                    "unit": "W/sr/m^2/s",
                    "quantity": "time density of radiance, averaged over each bin",
                    "clock": meta.clock,
                    "c_scene_units_per_s": meta.c,
                    "view": meta.view.trim(),
                    "photons_per_estimate": meta.n,
                    "photons_per_estimate_two_or_more_bounces": meta.n * meta.late_factor as usize,
                    "two_or_more_bounces_shared_by_blocks_of_pixels": meta.late_block,
                    "direct_light": if meta.direct_by_rays { "shadow rays along stratified eye rays" } else { "direct photons (no eye rays of its own)" },
                    "direct_light_eye_rays_per_pixel": meta.direct_by_rays.then_some(meta.direct_side * meta.direct_side),
                    "search_radius_bound_scene_units": meta.radius_bound,
                    "search_radius_bound_note": "no search goes past this radius: where photons are sparser an estimate takes the photons inside it, fewer than asked",
                    "software": crate::base::progress::software(),
                });
                crate::output::atomic::write_atomic(&side, |f| {
                    f.write_all(serde_json::to_string_pretty(&json).map_err(std::io::Error::other)?.as_bytes())
                })?;
                eprintln!("wrote {} ({h}x{w}x{t}x3 float32, W/sr/m²/s) and {}", out.display(), side.display());
            }
            "mp4" | "gif" => {
                let frames = (0..t).map(|b| {
                    let mut f = tone(cube, b, meta.exposure);
                    burn_label(&mut f, w, h, &frame_label(cube, b));
                    f
                });
                if e == "mp4" {
                    write_mp4(out, frames, w, h, meta.fps)?;
                } else {
                    write_gif(out, frames, w, h, meta.fps)?;
                }
                eprintln!("wrote {} ({t} frames at {} fps, {})", out.display(), meta.fps, meta.exposure_note);
            }
            "png" => {
                let k = t.min(16);
                let picks: Vec<usize> = (0..k).map(|i| if k == 1 { 0 } else { (i * (t - 1) + (k - 1) / 2) / (k - 1) }).collect();
                let frames: Vec<Vec<[u8; 3]>> = picks.iter().map(|&b| tone(cube, b, meta.exposure)).collect();
                let refs: Vec<&[[u8; 3]]> = frames.iter().map(|f| f.as_slice()).collect();
                let labels: Vec<String> = picks.iter().map(|&b| frame_label(cube, b)).collect();
                let cols = (k as f64).sqrt().ceil() as usize;
                let (rgb, sw, sh) = contact_sheet(&refs, w, h, &labels, cols);
                let exposure = meta.exposure.to_string();
                crate::output::png::write_png(out, sw, sh, &rgb, &[("exposure", &exposure), ("unit", "W/sr/m^2/s"), ("clock", &meta.clock)])?;
                eprintln!("wrote {} (contact sheet of {k} frames, {})", out.display(), meta.exposure_note);
            }
            "exr" | "hdr" => anyhow::bail!("{}: a cube has many frames; use a pattern such as frame%04d.{e}", out.display()),
            other => anyhow::bail!(
                "{}: unknown output type '.{other}' for a cube (use .npy, .mp4, .gif, .png, frame%04d.exr/.hdr, peak.png or arrival.png)",
                out.display()
            ),
        }
    }
    Ok(())
}

/// Expands one printf-style `%d` / `%04d` in a file name.
pub fn format_pattern(pattern: &str, i: usize) -> Result<String, String> {
    let start = pattern.find('%').ok_or("no % in the pattern")?;
    let rest = &pattern[start + 1..];
    let spec_len = rest.find('d').ok_or("the pattern needs %d or %04d")?;
    let spec = &rest[..spec_len];
    let width: usize = if spec.is_empty() { 0 } else { spec.trim_start_matches('0').parse().map_err(|_| "bad %d width")? };
    if rest[spec_len + 1..].contains('%') {
        return Err("only one %d is allowed".into());
    }
    Ok(format!("{}{:0width$}{}", &pattern[..start], i, &rest[spec_len + 1..], width = width))
}

/// Writes the x–t streak image of row `y` next to `near` as PNG and EXR.
pub fn write_streak(cube: &Cube, y: u32, near: &Path, meta: &CubeMeta) -> Result<(), OutputError> {
    let dir = near.parent().unwrap_or(Path::new("."));
    let data = cube.streak(y);
    let (w, h) = (cube.width, cube.bins.count as u32);
    let attrs = vec![
        ("QUANTITY".to_string(), format!("streak: row {y}, time downwards from {:e} s in steps of {:e} s", cube.bins.t0, cube.bins.dt)),
        ("UNIT".to_string(), "W/sr/m^2/s".to_string()),
        ("CLOCK".to_string(), meta.clock.clone()),
    ];
    let im = ImageMeta { view: None, exposure: meta.exposure, attrs };
    let png = dir.join(format!("streak-row{y}.png"));
    write_image(&png, w, h, &data, &im)?;
    write_image(&dir.join(format!("streak-row{y}.exr")), w, h, &data, &im)?;
    eprintln!("wrote {} and .exr (x across, time down)", png.display());
    Ok(())
}

/// AMCW time-of-flight images at modulation frequency `f` (Hz): phase (rad),
/// amplitude (W/sr/m², the fundamental's magnitude) and depth (m).
pub fn write_tof(cube: &Cube, f: f64, near: &Path, meta: &CubeMeta) -> anyhow::Result<()> {
    let dir = near.parent().unwrap_or(Path::new("."));
    let n = (cube.width * cube.height) as usize;
    let (mut phase, mut amp, mut depth) = (vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]);
    let omega = 2.0 * std::f64::consts::PI * f;
    let c_m = crate::base::units::C_METRES_PER_SECOND;
    for y in 0..cube.height {
        for x in 0..cube.width {
            let (mut re, mut im) = (0.0f64, 0.0f64);
            for b in 0..cube.bins.count {
                let v = luminance(cube.pixel(x, y, b)) as f64 * cube.bins.dt;
                let t = cube.bins.centre(b);
                re += v * (omega * t).cos();
                im -= v * (omega * t).sin();
            }
            let i = (y * cube.width + x) as usize;
            let ph = (-im.atan2(re)).rem_euclid(2.0 * std::f64::consts::PI);
            phase[i] = ph as f32;
            amp[i] = re.hypot(im) as f32;
            // The sensor sees the round trip: depth = c·φ/(4π f).
            depth[i] = (c_m * ph / (2.0 * omega)) as f32;
        }
    }
    let fs = format!("{f:e} Hz");
    for (name, data, unit) in [("tof-phase", &phase, "rad"), ("tof-amplitude", &amp, "W/sr/m^2"), ("tof-depth", &depth, "m")] {
        let p = dir.join(format!("{name}.exr"));
        write_exr_channels(&p, cube.width, cube.height, &[("Y", data)], &[("unit", unit), ("modulation", &fs), ("clock", &meta.clock)])?;
        eprintln!("wrote {} ({unit})", p.display());
    }
    let max_depth = c_m / (2.0 * f);
    let (rgb, w2, h2) = false_color(&depth, cube.width, cube.height, 0.0, max_depth as f32, "AMCW depth (m)", |v| format!("{v:.2}"));
    crate::output::png::write_png(&dir.join("tof-depth.png"), w2, h2, &rgb, &[("unit", "m"), ("modulation", &fs)])?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_ranges() {
        let (a, b, n) = parse_times("0..15ns:300").unwrap();
        assert_eq!((a, n), (0.0, 300));
        assert!((b - 15e-9).abs() < 1e-20);
        let (a, b, _) = parse_times("1ns..4ns:60").unwrap();
        assert!((a - 1e-9).abs() < 1e-20 && (b - 4e-9).abs() < 1e-20);
        let (a, _, _) = parse_times("2..5ns:3").unwrap();
        assert!((a - 2e-9).abs() < 1e-20);
        assert!(parse_times("5ns..1ns:10").is_err());
        assert!(parse_times("0..1ns").is_err());
        assert!(parse_times("0..1ns:0").is_err());
        assert!(parse_times("a..b:3").is_err());
    }

    #[test]
    fn patterns() {
        assert_eq!(format_pattern("f%04d.exr", 7).unwrap(), "f0007.exr");
        assert_eq!(format_pattern("f%d.hdr", 12).unwrap(), "f12.hdr");
        assert!(format_pattern("f.exr", 1).is_err());
        assert!(format_pattern("%d%d.exr", 1).is_err());
    }
}
