//! Reading images back as films, for comparing renders ([`super::metrics`]): OpenEXR
//! as the linear floats it holds (R, G, B of its first RGBA layer), PNG decoded from
//! sRGB to linear ([`super::srgb::decode`]).

use std::collections::HashMap;
use std::io::Cursor;
use std::path::Path;

use super::{Film, ImageFormat, srgb};
use crate::color::Rgb;
use crate::files;
use crate::{Error, Result};

/// The image at `path`, by its extension.
///
/// # Errors
/// [`Error::Invalid`] for an extension other than `.png` or `.exr`; [`Error::Load`]
/// naming the file for one that cannot be read or decoded.
pub fn read(path: &Path) -> Result<Film> {
    let format = ImageFormat::from_path(path)?;
    let bytes = files::read(path).map_err(|e| Error::load(path, e.to_string()))?;
    let film = match format {
        ImageFormat::Exr => read_exr(&bytes),
        ImageFormat::Png => read_png(&bytes),
    };
    film.map_err(|m| Error::load(path, m))
}

fn read_exr(bytes: &[u8]) -> std::result::Result<Film, String> {
    decode_exr(bytes).map(|(film, _)| film)
}

/// An OpenEXR image's first RGBA layer as a film (R, G, B), and the text attributes of
/// its header (the file's and the layer's), by name.
pub(super) fn decode_exr(bytes: &[u8]) -> std::result::Result<(Film, HashMap<String, String>), String> {
    use exr::prelude::{AttributeValue, ReadChannels, ReadLayers};
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| (size.width(), vec![Rgb::ZERO; size.width() * size.height()]),
            |(w, px): &mut (usize, Vec<Rgb>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = Rgb::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| format!("cannot read the EXR image: {e}"))?;
    // The file's own attributes may be read back as its layer's.
    let attributes = image.attributes.other.iter().chain(&image.layer_data.attributes.other);
    let text = attributes
        .filter_map(|(k, v)| match v {
            AttributeValue::Text(t) => Some((k.to_string(), t.to_string())),
            _ => None,
        })
        .collect();
    let size = image.layer_data.size;
    let (_, pixels) = image.layer_data.channel_data.pixels;
    Ok((film_of(size.width(), size.height(), pixels)?, text))
}

fn read_png(bytes: &[u8]) -> std::result::Result<Film, String> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .map_err(|e| format!("cannot read the PNG image: {e}"))?
        .to_rgb8();
    let (w, h) = img.dimensions();
    let code = |c: u8| srgb::decode(f32::from(c) / 255.0);
    let pixels = img.pixels().map(|p| Rgb::new(code(p[0]), code(p[1]), code(p[2]))).collect();
    film_of(w as usize, h as usize, pixels)
}

fn film_of(width: usize, height: usize, pixels: Vec<Rgb>) -> std::result::Result<Film, String> {
    let too_large = || format!("a {width}×{height} image is too large");
    let (w, h) = (u32::try_from(width).map_err(|_| too_large())?, u32::try_from(height).map_err(|_| too_large())?);
    let mut film = Film::new(w, h);
    for (i, p) in pixels.into_iter().enumerate() {
        film.set_pixel((i % width) as u32, (i / width) as u32, p);
    }
    Ok(film)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_and_png_read_back_what_was_written() {
        let dir = tempfile::tempdir().unwrap();
        let mut f = Film::new(3, 2);
        f.set_pixel(0, 0, Rgb::new(-0.25, 0.5, 7.0));
        f.set_pixel(2, 1, Rgb::new(0.18, 1.0, 0.0));
        let exr = dir.path().join("a.exr");
        f.write(&exr).unwrap();
        let back = read(&exr).unwrap();
        assert_eq!(back.pixels(), f.pixels(), "EXR keeps linear floats, negative ones too");
        let png = dir.path().join("a.png");
        f.write(&png).unwrap();
        let back = read(&png).unwrap();
        assert_eq!(back.to_srgb8(), f.to_srgb8(), "PNG: the same 8-bit codes");
        let e = read(&dir.path().join("missing.exr")).unwrap_err().to_string();
        assert!(e.contains("missing.exr"), "{e}");
        std::fs::write(dir.path().join("bad.exr"), b"not an image").unwrap();
        let e = read(&dir.path().join("bad.exr")).unwrap_err().to_string();
        assert!(e.contains("bad.exr") && e.contains("cannot read the EXR image"), "{e}");
    }
}
