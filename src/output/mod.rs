//! Output writers: Radiance RGBE pictures (`.hdr`/`.pic`), OpenEXR float
//! images, tone-mapped PNG previews, PLY point clouds, NumPy arrays and
//! Radiance meshes (`.rtm`, `rtm.rs`).
//!
//! Every file is written atomically ([`atomic`]): a temporary file beside
//! the destination is renamed over it only once complete, so an interrupted
//! render never leaves a half-written output. A path of `-` means standard
//! output (RGBE pictures, PLY and NumPy streams).
//!
//! [`write_image`] picks the image format from the extension
//! (case-insensitive): `.hdr`, `.pic`, `.rgbe` -> Radiance, `.exr` -> OpenEXR,
//! `.png` -> 8-bit sRGB. [`ImageMeta::attrs`] (unit, quantity, time, ...)
//! become HDR header lines, EXR string attributes and PNG `tEXt` chunks.

pub mod atomic;
pub mod colorbar;
pub mod colormap;
pub mod exr;
pub mod hdr;
pub mod npy;
pub mod partial;
pub mod plot;
pub mod ply;
pub mod png;
pub mod rtm;
pub mod sheet;
pub mod text;
pub mod tonemap;
pub mod video;

use std::path::{Path, PathBuf};

/// Failure to write (or read back) an output; always names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}: {err}", path.display())]
    Io { path: PathBuf, err: std::io::Error },
    /// Bad data or an unsupported request, with what was expected.
    #[error("{}: {msg}", path.display())]
    Format { path: PathBuf, msg: String },
}

impl OutputError {
    pub(crate) fn io(path: &Path, err: std::io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            err,
        }
    }
    pub(crate) fn format(path: &Path, msg: impl Into<String>) -> Self {
        OutputError::Format {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }
}

/// Image file formats, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Hdr,
    Exr,
    Png,
    /// NumPy array (H, W, 3) float32, the values unscaled (no metadata).
    Npy,
}

/// The image format for `path`'s extension; `-` (standard output) is HDR.
pub fn format_from_path(path: &Path) -> Result<ImageFormat, OutputError> {
    if path.as_os_str() == "-" {
        return Ok(ImageFormat::Hdr);
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("hdr" | "pic" | "rgbe") => Ok(ImageFormat::Hdr),
        Some("exr") => Ok(ImageFormat::Exr),
        Some("png") => Ok(ImageFormat::Png),
        Some("npy") => Ok(ImageFormat::Npy),
        other => Err(OutputError::format(
            path,
            format!(
                "{} (supported: .hdr/.pic/.rgbe Radiance picture, .exr OpenEXR, .png 8-bit preview, .npy NumPy array)",
                match other {
                    Some(e) => format!("unknown image extension '.{e}'"),
                    None => "no image extension".to_string(),
                }
            ),
        )),
    }
}

/// What is stored beside the pixels.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImageMeta {
    /// Radiance view string (as [`crate::scene::view::View::to_radiance`]),
    /// stored as `VIEW=` (HDR), `radiance_view` (EXR, where `view` is a
    /// reserved name) and `view` (PNG text).
    pub view: Option<String>,
    /// Multiplier applied before PNG tone mapping; 0, negative or not
    /// finite means [`tonemap::auto_exposure`]. HDR and EXR keep the
    /// unscaled values.
    pub exposure: f32,
    /// Key/value pairs such as ("unit", "W/sr/m2"), ("TIME", "5e-09").
    pub attrs: Vec<(String, String)>,
}


/// Writes a `width` x `height` RGB image (row 0 at the top) in the format
/// given by `path`'s extension.
pub fn write_image(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[[f32; 3]],
    meta: &ImageMeta,
) -> Result<(), OutputError> {
    check_size(path, width, height, pixels.len())?;
    match format_from_path(path)? {
        ImageFormat::Hdr => {
            let header = hdr::HdrHeader {
                view: meta.view.clone(),
                // Values are stored unscaled: EXPOSURE=1 tells Radiance's tools so.
                exposure: Some(1.0),
                extra: meta.attrs.clone(),
                software: crate::base::progress::software(),
            };
            atomic::write_atomic(path, |w| hdr::write_hdr(w, width, height, pixels, &header))
        }
        ImageFormat::Exr => {
            let mut attrs: Vec<(&str, &str)> = meta
                .attrs
                .iter()
                .map(|(k, v)| (k.as_str(), v.as_str()))
                .collect();
            if let Some(v) = &meta.view {
                attrs.push(("radiance_view", v.trim())); // "view" is a reserved EXR name
            }
            exr::write_exr(path, width, height, pixels, &attrs)
        }
        ImageFormat::Npy => npy::write_npy_f32(path, &[height as usize, width as usize, 3], pixels.as_flattened()),
        ImageFormat::Png => {
            let exposure = if meta.exposure.is_finite() && meta.exposure > 0.0 {
                meta.exposure
            } else {
                tonemap::auto_exposure(pixels)
            };
            let rgb = tonemap::to_srgb8(pixels, exposure);
            let exposure_text = exposure.to_string();
            let software = crate::base::progress::software();
            let mut text: Vec<(&str, &str)> =
                vec![("Software", &software), ("exposure", &exposure_text)];
            if let Some(v) = &meta.view {
                text.push(("view", v.trim()));
            }
            text.extend(meta.attrs.iter().map(|(k, v)| (k.as_str(), v.as_str())));
            png::write_png(path, width, height, &rgb, &text)
        }
    }
}

/// Rejects a pixel buffer that does not hold `width` x `height` values.
pub(crate) fn check_size(
    path: &Path,
    width: u32,
    height: u32,
    len: usize,
) -> Result<(), OutputError> {
    if width == 0 || height == 0 || width as usize * height as usize != len {
        return Err(OutputError::format(
            path,
            format!(
                "a {width}x{height} image needs {} pixels, got {len}",
                width as usize * height as usize
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_extension() {
        assert_eq!(
            format_from_path(Path::new("a/b.HDR")).unwrap(),
            ImageFormat::Hdr
        );
        assert_eq!(
            format_from_path(Path::new("x.pic")).unwrap(),
            ImageFormat::Hdr
        );
        assert_eq!(format_from_path(Path::new("-")).unwrap(), ImageFormat::Hdr);
        assert_eq!(
            format_from_path(Path::new("x.Exr")).unwrap(),
            ImageFormat::Exr
        );
        assert_eq!(
            format_from_path(Path::new("x.png")).unwrap(),
            ImageFormat::Png
        );
        let e = format_from_path(Path::new("out.tif"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("out.tif: unknown image extension '.tif'") && e.contains(".exr"),
            "{e}"
        );
        assert!(format_from_path(Path::new("out"))
            .unwrap_err()
            .to_string()
            .contains("no image extension"));
    }

    #[test]
    fn write_image_dispatches_and_checks_size() {
        let dir = tempfile::tempdir().unwrap();
        let px = vec![[0.5f32, 0.25, 0.125]; 6];
        let meta = ImageMeta {
            view: Some(" -vtv -vp 0 0 0".into()),
            exposure: 1.0,
            attrs: vec![("unit".into(), "W/sr/m2".into())],
        };
        for name in ["a.hdr", "a.exr", "a.png"] {
            let p = dir.path().join(name);
            write_image(&p, 3, 2, &px, &meta).unwrap();
            assert!(std::fs::metadata(&p).unwrap().len() > 0, "{name}");
        }
        let (w, h, back, header) = hdr::read_hdr(&mut std::io::BufReader::new(
            std::fs::File::open(dir.path().join("a.hdr")).unwrap(),
        ))
        .unwrap();
        assert_eq!((w, h, back.len()), (3, 2, 6));
        assert!(header.iter().any(|l| l == "VIEW= -vtv -vp 0 0 0"));
        write_image(&dir.path().join("a.npy"), 3, 2, &px, &meta).unwrap();
        let (shape, values) = npy::read_npy_f32(&dir.path().join("a.npy")).unwrap();
        assert_eq!((shape, &values[..3]), (vec![2, 3, 3], &[0.5, 0.25, 0.125][..]));
        assert!(header.iter().any(|l| l == "unit=W/sr/m2"));

        let e = write_image(&dir.path().join("b.hdr"), 4, 2, &px, &meta)
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("a 4x2 image needs 8 pixels, got 6"), "{e}");
        assert!(!dir.path().join("b.hdr").exists());
    }
}
