//! Image files: PNG (8-bit sRGB, clamped) and OpenEXR (linear 32-bit float RGB),
//! written atomically: into a temporary file in the destination's folder, synced, then
//! renamed over the destination, so a reader never sees a half-written image and a
//! failed write leaves nothing behind.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use image::ImageEncoder;
use image::codecs::png::PngEncoder;

use super::Film;
use crate::{Error, Result};

/// Writes `path` atomically: `write` fills a temporary file next to it, which is then
/// synced and renamed to `path`. On any error the temporary file is removed.
///
/// # Errors
/// [`Error::Io`] naming `path` (or the temporary file) when a step fails, or what
/// `write` returns.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> Result<()>) -> Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| Error::Invalid(format!("{}: not a file name", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| Error::Io { path: p, source }
    };
    let file = OpenOptions::new().write(true).create_new(true).open(&tmp).map_err(io(&tmp))?;
    let result = (|| {
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| Error::Io { path: tmp.clone(), source: e.into_error() })?;
        file.sync_all().map_err(io(&tmp))?;
        drop(file);
        fs::rename(&tmp, path).map_err(io(path))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Encodes `film` as an 8-bit sRGB PNG ([`super::srgb::to_u8`] per channel).
///
/// # Errors
/// [`Error::Io`] when encoding or writing fails.
pub fn write_png(film: &Film, path: &Path, w: &mut impl Write) -> Result<()> {
    let bytes = film.to_srgb8();
    PngEncoder::new(w)
        .write_image(&bytes, film.width(), film.height(), image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(e) })
}

/// Encodes `film` as a linear float RGB OpenEXR image (the exr crate's defaults:
/// 32-bit float channels R, G, B).
///
/// # Errors
/// [`Error::Io`] when encoding or writing fails.
pub fn write_exr(film: &Film, path: &Path, w: &mut (impl Write + Seek)) -> Result<()> {
    use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage};
    let width = film.width() as usize;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = film.pixels()[y * width + x];
        (p.x, p.y, p.z)
    });
    Image::from_channels((width, film.height() as usize), channels)
        .write()
        .non_parallel()
        .to_buffered(w)
        .map_err(|e| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(e.to_string()) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Rgb;

    fn film_of(values: &[Rgb], width: u32) -> Film {
        let mut f = Film::new(width, values.len() as u32 / width);
        for (i, v) in values.iter().enumerate() {
            f.set_pixel(i as u32 % width, i as u32 / width, *v);
        }
        f
    }

    #[test]
    fn png_is_srgb_encoded_and_clamped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        // sRGB(0.5) = 1.055·0.5^(1/2.4) − 0.055 = 0.735357, ·255 = 187.516, rounded to 188.
        let f = film_of(
            &[Rgb::new(0.0, 1.0, 0.5), Rgb::new(-1.0, 7.0, 0.18), Rgb::new(0.0031308, 0.001, 1e-9), Rgb::ONE],
            2,
        );
        f.write(&path).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (2, 2));
        assert_eq!(img.as_raw().as_slice(), &[0, 255, 188, 0, 255, 118, 10, 3, 0, 255, 255, 255]);
    }

    #[test]
    fn exr_round_trips_linear_floats_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.exr");
        let mut rng = crate::geom::SplitMix64(3);
        let values: Vec<Rgb> = (0..35)
            .map(|i| match i {
                0 => Rgb::new(0.0, 1e-30, 65504.0),
                1 => Rgb::new(1e6, 0.5, 0.1),
                _ => Rgb::new(rng.next_f32(), 10.0 * rng.next_f32(), 1e-3 * rng.next_f32()),
            })
            .collect();
        let f = film_of(&values, 7);
        f.write(&path).unwrap();
        let read = exr::prelude::read_first_rgba_layer_from_file(
            &path,
            |res, _| vec![Rgb::ZERO; res.width() * res.height()],
            |px: &mut Vec<Rgb>, pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * 7 + pos.x()] = Rgb::new(r, g, b),
        )
        .unwrap();
        let got = &read.layer_data.channel_data.pixels;
        assert_eq!(got.len(), values.len());
        for (a, b) in got.iter().zip(&values) {
            assert_eq!(a.to_array().map(f32::to_bits), b.to_array().map(f32::to_bits));
        }
    }

    #[test]
    fn writes_are_atomic_and_leave_no_temporary_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.png");
        let f = film_of(&[Rgb::splat(0.5); 4], 2);
        f.write(&path).unwrap();
        f.write(&path).unwrap(); // overwrite
        film_of(&[Rgb::ONE; 4], 2).write(&dir.path().join("out.exr")).unwrap();
        let mut names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        names.sort();
        assert_eq!(names, ["out.exr", "out.png"]);
        // Failures leave nothing: an unknown format is refused before any file is made, and
        // a missing folder fails to create the temporary file.
        let e = f.write(&dir.path().join("out.bmp")).unwrap_err().to_string();
        assert!(e.contains("unknown image format"), "{e}");
        assert!(f.write(&dir.path().join("missing/out.png")).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        assert_eq!(super::super::partial_path(&path), dir.path().join("out.partial.png"));
    }
}
