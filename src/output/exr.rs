//! OpenEXR output: float32 RGB images, or any set of named float32
//! channels (e.g. an arrival-time image `T`), with string attributes such as
//! unit, quantity and time stored in the header. ZIP-compressed scanlines,
//! row 0 at the top (EXR's increasing-y line order). Written atomically.
//! Attribute names and values must be Latin-1, as EXR's text type is.

use super::atomic::AtomicFile;
use super::OutputError;
use ::exr::meta::attribute::{AttributeValue, Text};
use ::exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes,
    SpecificChannels, Vec2, WritableImage,
};
use std::path::Path;

/// Writes float32 RGB `pixels` (row 0 at the top) with string `attrs`.
pub fn write_exr(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[[f32; 3]],
    attrs: &[(&str, &str)],
) -> Result<(), OutputError> {
    super::check_size(path, width, height, pixels.len())?;
    let w = width as usize;
    let channels = SpecificChannels::rgb(|p: Vec2<usize>| {
        let c = pixels[p.y() * w + p.x()];
        (c[0], c[1], c[2])
    });
    let layer = Layer::new(
        (w, height as usize),
        layer_attributes(path, attrs)?,
        Encoding::SMALL_LOSSLESS,
        channels,
    );
    write_file(path, |f| Image::from_layer(layer).write().to_unbuffered(f))
}

/// Writes single-value float32 channels, each `width * height` values with
/// row 0 at the top, named as given (`"T"`, `"Y"`, ...).
pub fn write_exr_channels(
    path: &Path,
    width: u32,
    height: u32,
    channels: &[(&str, &[f32])],
    attrs: &[(&str, &str)],
) -> Result<(), OutputError> {
    if channels.is_empty() {
        return Err(OutputError::format(
            path,
            "an EXR image needs at least one channel",
        ));
    }
    let mut list = Vec::with_capacity(channels.len());
    for (name, data) in channels {
        super::check_size(path, width, height, data.len())?;
        let name = text(path, name)?;
        list.push(AnyChannel::new(name, FlatSamples::F32(data.to_vec())));
    }
    let size = (width as usize, height as usize);
    let layer = Layer::new(
        size,
        layer_attributes(path, attrs)?,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list.into()),
    );
    write_file(path, |f| Image::from_layer(layer).write().to_unbuffered(f))
}

fn text(path: &Path, s: &str) -> Result<Text, OutputError> {
    Text::new_or_none(s).ok_or_else(|| {
        OutputError::format(path, format!("'{s}' is not Latin-1 text, as EXR needs"))
    })
}

fn layer_attributes(path: &Path, attrs: &[(&str, &str)]) -> Result<LayerAttributes, OutputError> {
    let mut layer_attrs = LayerAttributes::default();
    layer_attrs.software_name = Some(text(path, &crate::base::progress::software())?);
    for (k, v) in attrs {
        layer_attrs
            .other
            .insert(text(path, k)?, AttributeValue::Text(text(path, v)?));
    }
    Ok(layer_attrs)
}

/// Runs the EXR encoder in memory, puts the header's attributes in name
/// order and writes the bytes to a temporary file that it commits. The exr
/// crate keeps attributes in a `HashMap`, whose order changes from run to
/// run; sorted, the same image gives the same bytes.
fn write_file(
    path: &Path,
    encode: impl FnOnce(&mut std::io::Cursor<Vec<u8>>) -> ::exr::error::UnitResult,
) -> Result<(), OutputError> {
    let mut buf = std::io::Cursor::new(Vec::new());
    encode(&mut buf).map_err(|e| OutputError::format(path, format!("cannot write EXR: {e}")))?;
    let mut bytes = buf.into_inner();
    sort_attributes(&mut bytes).ok_or_else(|| OutputError::format(path, "the EXR encoder wrote an unexpected header"))?;
    let mut file = AtomicFile::create(path)?;
    std::io::Write::write_all(file.file(), &bytes).map_err(|e| OutputError::io(path, e))?;
    file.commit()
}

/// Sorts the attributes of a single-part EXR header by name, in place: the
/// header keeps its length, so the offsets after it stay valid.
fn sort_attributes(bytes: &mut [u8]) -> Option<()> {
    let cstr = |at: usize| bytes.get(at..)?.iter().position(|&b| b == 0).map(|n| at + n + 1);
    let mut at = 8;
    let mut attrs: Vec<(usize, usize)> = Vec::new();
    while *bytes.get(at)? != 0 {
        let after_type = cstr(cstr(at)?)?;
        let size = i32::from_le_bytes(bytes.get(after_type..after_type + 4)?.try_into().ok()?);
        let end = after_type + 4 + usize::try_from(size).ok()?;
        bytes.get(..end)?;
        attrs.push((at, end));
        at = end;
    }
    let name = |&(a, _): &(usize, usize)| bytes[a..].split(|&b| b == 0).next().unwrap_or_default().to_vec();
    let mut sorted = attrs.clone();
    sorted.sort_by_key(name);
    let header: Vec<u8> = sorted.iter().flat_map(|&(a, b)| bytes[a..b].to_vec()).collect();
    bytes[8..at].copy_from_slice(&header);
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ::exr::prelude::{read_all_flat_layers_from_file, read_first_rgba_layer_from_file};

    #[test]
    fn the_same_image_gives_the_same_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let px = vec![[1.0f32, 2.0, 3.0]; 4];
        let attrs: Vec<(String, String)> = (0..12).map(|i| (format!("KEY{i}"), format!("value {i}"))).collect();
        let attrs: Vec<(&str, &str)> = attrs.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let files: Vec<Vec<u8>> = (0..4)
            .map(|i| {
                let p = dir.path().join(format!("{i}.exr"));
                write_exr(&p, 2, 2, &px, &attrs).unwrap();
                std::fs::read(&p).unwrap()
            })
            .collect();
        assert!(files.windows(2).all(|w| w[0] == w[1]), "EXR bytes depend on the attribute map's order");
        let img = read_all_flat_layers_from_file(dir.path().join("0.exr")).unwrap();
        assert_eq!(img.layer_data[0].attributes.other.len(), 12);
    }

    #[test]
    fn rgb_round_trip_with_attributes() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.exr");
        let px: Vec<[f32; 3]> = (0..6)
            .map(|i| [i as f32 * 1e-9, 1e6 + i as f32, -0.5])
            .collect();
        write_exr(&p, 3, 2, &px, &[("unit", "W/sr/m2"), ("time", "5e-09")]).unwrap();

        let img = read_first_rgba_layer_from_file(
            &p,
            |res, _| (res.width(), vec![[0f32; 3]; res.area()]),
            |(w, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = [r, g, b]
            },
        )
        .unwrap();
        let layer = &img.layer_data;
        assert_eq!(layer.size, Vec2(3, 2));
        assert_eq!(layer.channel_data.pixels.1, px, "float32 is stored exactly");
        let get = |k: &str| layer.attributes.other.get(&Text::from(k)).cloned();
        assert_eq!(
            get("unit"),
            Some(AttributeValue::Text(Text::from("W/sr/m2")))
        );
        assert_eq!(get("time"), Some(AttributeValue::Text(Text::from("5e-09"))));
    }

    #[test]
    fn single_channel() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.exr");
        let t: Vec<f32> = (0..8).map(|i| i as f32 * 0.25).collect();
        write_exr_channels(&p, 4, 2, &[("T", &t)], &[("unit", "s")]).unwrap();
        let img = read_all_flat_layers_from_file(&p).unwrap();
        let ch = &img.layer_data[0].channel_data.list[0];
        assert_eq!(ch.name, Text::from("T"));
        assert_eq!(ch.sample_data, FlatSamples::F32(t));
    }

    #[test]
    fn errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.exr");
        let e = write_exr(&p, 2, 2, &[[0.0; 3]; 4], &[("unit", "W/sr/m\u{2082}")])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&p.display().to_string()) && e.contains("Latin-1"),
            "{e}"
        );
        assert!(write_exr_channels(&p, 2, 2, &[("T", &[0.0; 3])], &[]).is_err());
        assert!(!p.exists());
    }
}
