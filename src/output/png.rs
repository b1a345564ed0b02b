//! 8-bit sRGB PNG previews with text metadata (exposure, unit, time, ...).
//!
//! Pixels come already tone mapped (see [`super::tonemap`]); the file is
//! tagged sRGB. Each `(keyword, text)` pair becomes a `tEXt` chunk, or an
//! `iTXt` (UTF-8) chunk when the text is not Latin-1. Keywords must be 1-79
//! Latin-1 characters, as the PNG specification requires.

use super::atomic::write_atomic;
use super::OutputError;
use std::io;
use std::path::Path;

/// Writes `rgb8` (row 0 at the top) to `path` (`-` = standard output).
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    rgb8: &[[u8; 3]],
    text: &[(&str, &str)],
) -> Result<(), OutputError> {
    super::check_size(path, width, height, rgb8.len())?;
    let latin1 = |s: &str| s.chars().all(|c| (c as u32) < 256);
    for (k, _) in text {
        let n = k.chars().count();
        if !(1..=79).contains(&n) || !latin1(k) || k.starts_with(' ') || k.ends_with(' ') {
            return Err(OutputError::format(
                path,
                format!("'{k}' cannot be a PNG text keyword (1-79 Latin-1 characters, no leading/trailing space)"),
            ));
        }
    }
    write_atomic(path, |w| {
        let mut enc = ::png::Encoder::new(w, width, height);
        enc.set_color(::png::ColorType::Rgb);
        enc.set_depth(::png::BitDepth::Eight);
        enc.set_source_srgb(::png::SrgbRenderingIntent::Perceptual);
        for (k, v) in text {
            let r = if latin1(v) {
                enc.add_text_chunk(k.to_string(), v.to_string())
            } else {
                enc.add_itxt_chunk(k.to_string(), v.to_string())
            };
            r.map_err(io::Error::other)?;
        }
        let mut writer = enc.write_header().map_err(io::Error::other)?;
        writer
            .write_image_data(rgb8.as_flattened())
            .map_err(io::Error::other)?;
        writer.finish().map_err(io::Error::other)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_text() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let px: Vec<[u8; 3]> = (0..12u8).map(|i| [i, 2 * i, 255 - i]).collect();
        write_png(
            &p,
            4,
            3,
            &px,
            &[
                ("exposure", "0.5"),
                ("unit", "W/sr/m²"),
                ("time", "1.5 ns ≈ 45 cm"),
            ],
        )
        .unwrap();

        let dec = ::png::Decoder::new(io::BufReader::new(std::fs::File::open(&p).unwrap()));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (4, 3));
        assert_eq!(&buf[..info.buffer_size()], px.as_flattened());
        let meta = reader.info();
        let latin: Vec<(&str, &str)> = meta
            .uncompressed_latin1_text
            .iter()
            .map(|c| (c.keyword.as_str(), c.text.as_str()))
            .collect();
        assert_eq!(latin, [("exposure", "0.5"), ("unit", "W/sr/m²")]);
        assert_eq!(meta.utf8_text.len(), 1);
        assert_eq!(meta.utf8_text[0].keyword, "time");
        assert_eq!(meta.utf8_text[0].get_text().unwrap(), "1.5 ns ≈ 45 cm");
        assert!(meta.srgb.is_some());
    }

    #[test]
    fn bad_keyword_and_size() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("y.png");
        let e = write_png(&p, 1, 1, &[[0; 3]], &[("", "x")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot be a PNG text keyword"), "{e}");
        assert!(write_png(&p, 2, 1, &[[0; 3]], &[]).is_err());
        assert!(!p.exists());
    }
}
