//! The film: the rendered image in linear RGB radiance, and its output files.
//!
//! Each pixel holds the box-filtered mean of its samples, L = (1/N) Σ L(sample), in
//! linear Rec. 709 RGB (W·sr⁻¹·m⁻²). Output by file extension: `.png` is sRGB-encoded
//! and clamped to 8 bits ([`srgb`]); `.exr` keeps the linear floats. Files are written
//! atomically ([`output::write_atomic`]).

pub mod input;
pub mod metrics;
pub mod output;
pub mod parts;
pub mod srgb;

use std::path::{Path, PathBuf};

use crate::color::Rgb;
use crate::{Error, Result};

/// An image file format, chosen by the output file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// `.png`: 8-bit sRGB, clamped.
    Png,
    /// `.exr`: linear 32-bit float RGB.
    Exr,
}

impl ImageFormat {
    /// The format for `path`'s extension (case-insensitive).
    ///
    /// # Errors
    /// [`Error::Invalid`] for a missing or unknown extension, so that the CLI can
    /// refuse before rendering.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            Some(other) => Err(Error::Invalid(format!(
                "{}: unknown image format '.{other}' (expected .png or .exr)",
                path.display()
            ))),
            None => Err(Error::Invalid(format!("{}: no file extension (expected .png or .exr)", path.display()))),
        }
    }
}

/// Where a render keeps its checkpoint, the tiles done so far ([`parts`]): `out.png` →
/// `out.partial.exr` (always EXR: linear floats, bit for bit, with the render's
/// description).
#[must_use]
pub fn partial_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!("{stem}.partial.exr"))
}

/// A `width`×`height` image of linear RGB radiance, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    width: u32,
    height: u32,
    pixels: Vec<Rgb>,
}

impl Film {
    /// A black film.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Film { width, height, pixels: vec![Rgb::ZERO; width as usize * height as usize] }
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// All pixels, row by row from the top.
    #[must_use]
    pub fn pixels(&self) -> &[Rgb] {
        &self.pixels
    }

    /// The pixel at column `x`, row `y` (from the top).
    ///
    /// # Panics
    /// When (x, y) is outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}×{}", self.width, self.height);
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Sets the pixel at (x, y).
    ///
    /// # Panics
    /// When (x, y) is outside the image.
    pub fn set_pixel(&mut self, x: u32, y: u32, value: Rgb) {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}×{}", self.width, self.height);
        self.pixels[y as usize * self.width as usize + x as usize] = value;
    }

    /// The image as 8-bit sRGB bytes, RGB interleaved ([`srgb::to_u8`]).
    #[must_use]
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels.iter().flat_map(|p| [srgb::to_u8(p.x), srgb::to_u8(p.y), srgb::to_u8(p.z)]).collect()
    }

    /// Writes the image to `path`, as PNG or EXR by its extension, atomically.
    ///
    /// # Errors
    /// [`Error::Invalid`] for an unknown extension; [`Error::Io`] when writing fails.
    pub fn write(&self, path: &Path) -> Result<()> {
        let format = ImageFormat::from_path(path)?;
        output::write_atomic(path, |w| match format {
            ImageFormat::Png => output::write_png(self, path, w),
            ImageFormat::Exr => output::write_exr(self, path, w),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_extension() {
        assert_eq!(ImageFormat::from_path(Path::new("a/b.png")).unwrap(), ImageFormat::Png);
        assert_eq!(ImageFormat::from_path(Path::new("b.EXR")).unwrap(), ImageFormat::Exr);
        let e = ImageFormat::from_path(Path::new("b.bmp")).unwrap_err().to_string();
        assert!(e.contains("'.bmp'") && e.contains(".png or .exr"), "{e}");
        assert!(ImageFormat::from_path(Path::new("noext")).is_err());
    }

    #[test]
    fn partial_paths_are_exr() {
        assert_eq!(partial_path(Path::new("out/x.png")), PathBuf::from("out/x.partial.exr"));
        assert_eq!(partial_path(Path::new("x.exr")), PathBuf::from("x.partial.exr"));
    }

    #[test]
    fn pixels_are_row_major_from_the_top() {
        let mut f = Film::new(3, 2);
        f.set_pixel(2, 1, Rgb::new(1.0, 0.5, 0.0));
        assert_eq!(f.pixels()[5], Rgb::new(1.0, 0.5, 0.0));
        assert_eq!(f.pixel(2, 1), Rgb::new(1.0, 0.5, 0.0));
        assert_eq!(&f.to_srgb8()[15..18], &[255, 188, 0]);
    }
}
