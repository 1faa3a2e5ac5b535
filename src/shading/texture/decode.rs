//! Decoding an encoded image (PNG, JPEG) into a [`MipMap`], with its memory known
//! first.
//!
//! * [`dimensions`] reads only the image's header, and [`pyramid_bytes`] says what
//!   the decoded texture will take: 16 B per texel (linear `f32` RGBA) on every level
//!   of the pyramid [`MipMap::new`] builds, summed exactly (about 4/3 of level 0).
//!   The caller checks that against its budget before anything is decoded.
//! * The decoder itself is held to [`image::Limits`]: the header's size, and an
//!   allocation limit (the per-texture budget), so that its own buffers are bounded too.
//! * The decoded buffer (1 to 8 B per texel) is converted directly into the level-0
//!   texels and dropped before the pyramid is built: the peak is that buffer plus one
//!   `f32` copy (not, as with `into_rgba32f`, two). The conversion is the `image`
//!   crate's own arithmetic, bit for bit: 8- and 16-bit RGB(A) divide by 255 or
//!   65535; grey and grey+alpha multiply by 1/255 or 1/65535 (the crate converts
//!   those through its colour pipeline, which does); a missing alpha is 1.

use std::collections::TryReserveError;
use std::io::Cursor;

use glam::Vec4;
use image::DynamicImage;
use rayon::prelude::*;

use super::image::{MipMap, srgb_to_linear};

/// Bytes per texel of a decoded texture: linear `f32` RGBA.
pub const TEXEL_BYTES: u64 = size_of::<Vec4>() as u64;

/// The width and height of an encoded image, from its header alone.
///
/// # Errors
/// The decoder's message for an unknown format or a broken header.
pub fn dimensions(bytes: &[u8]) -> Result<(u32, u32), String> {
    image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?
        .into_dimensions()
        .map_err(|e| e.to_string())
}

/// Bytes a `width`×`height` texture takes decoded: [`TEXEL_BYTES`] per texel on each
/// level of its pyramid, halving (rounding down, at least 1) to 1×1 as
/// [`MipMap::new`] does.
#[must_use]
pub fn pyramid_bytes(width: u32, height: u32) -> u64 {
    let (mut w, mut h) = (u64::from(width), u64::from(height));
    let mut texels = w * h;
    while w > 1 || h > 1 {
        (w, h) = ((w / 2).max(1), (h / 2).max(1));
        texels += w * h;
    }
    texels * TEXEL_BYTES
}

impl MipMap {
    /// Decodes an encoded image (PNG, JPEG) into a pyramid; `srgb` for colour data.
    /// The decoder may allocate at most `max_alloc` bytes (callers check the texture's
    /// [`pyramid_bytes`] against their budget first).
    ///
    /// # Errors
    /// The decoder's message (also when the image is over `max_alloc`).
    pub fn decode(bytes: &[u8], srgb: bool, max_alloc: u64) -> Result<Self, String> {
        let (width, height) = dimensions(bytes)?;
        if width == 0 || height == 0 {
            return Err("the image is empty".into());
        }
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(width);
        limits.max_image_height = Some(height);
        limits.max_alloc = Some(max_alloc);
        let mut reader =
            image::ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| e.to_string())?;
        reader.limits(limits);
        let image = reader.decode().map_err(|e| e.to_string())?;
        if (image.width(), image.height()) != (width, height) {
            return Err(format!("decoded {}×{}, but its header says {width}×{height}", image.width(), image.height()));
        }
        let texels = linear_texels(image, srgb).map_err(|e| format!("{width}×{height} texels: {e}"))?;
        MipMap::try_new(width, height, texels).map_err(|e| format!("the mip maps of {width}×{height} texels: {e}"))
    }
}

/// The texels of `image` as linear RGBA, row-major from the top, converted straight
/// from its decoded buffer (which is dropped on return); sRGB-decoded when `srgb`.
fn linear_texels(image: DynamicImage, srgb: bool) -> Result<Vec<Vec4>, TryReserveError> {
    /// 1/255 and 1/65535 as the `image` crate's colour pipeline computes them.
    const R8: f32 = 1.0 / u8::MAX as f32;
    const R16: f32 = 1.0 / u16::MAX as f32;
    let d8 = |c: u8| (f32::from(c) / 255.0).clamp(0.0, 1.0);
    let d16 = |c: u16| (f32::from(c) / 65535.0).clamp(0.0, 1.0);
    let grey = |l: f32, a: f32| Vec4::new(l, l, l, a);
    match image {
        DynamicImage::ImageLuma8(b) => texels(b.as_raw(), 1, srgb, |p| grey(f32::from(p[0]) * R8, 1.0)),
        DynamicImage::ImageLumaA8(b) => {
            texels(b.as_raw(), 2, srgb, |p| grey(f32::from(p[0]) * R8, f32::from(p[1]) * R8))
        }
        DynamicImage::ImageRgb8(b) => texels(b.as_raw(), 3, srgb, |p| Vec4::new(d8(p[0]), d8(p[1]), d8(p[2]), 1.0)),
        DynamicImage::ImageRgba8(b) => {
            texels(b.as_raw(), 4, srgb, |p| Vec4::new(d8(p[0]), d8(p[1]), d8(p[2]), d8(p[3])))
        }
        DynamicImage::ImageLuma16(b) => texels(b.as_raw(), 1, srgb, |p| grey(f32::from(p[0]) * R16, 1.0)),
        DynamicImage::ImageLumaA16(b) => {
            texels(b.as_raw(), 2, srgb, |p| grey(f32::from(p[0]) * R16, f32::from(p[1]) * R16))
        }
        DynamicImage::ImageRgb16(b) => texels(b.as_raw(), 3, srgb, |p| Vec4::new(d16(p[0]), d16(p[1]), d16(p[2]), 1.0)),
        DynamicImage::ImageRgba16(b) => {
            texels(b.as_raw(), 4, srgb, |p| Vec4::new(d16(p[0]), d16(p[1]), d16(p[2]), d16(p[3])))
        }
        // Float images (no enabled format decodes to them) and future layouts: the
        // crate's own conversion (one more copy, except for RGBA f32 itself).
        other => texels(other.into_rgba32f().as_raw(), 4, srgb, Vec4::from_slice),
    }
}

/// `raw` in pixels of `channels` samples, each made a texel by `texel`, then
/// sRGB-decoded (colour channels only) when `srgb`; written straight into one
/// allocation (which may fail).
fn texels<T: Sync>(
    raw: &[T],
    channels: usize,
    srgb: bool,
    texel: impl Fn(&[T]) -> Vec4 + Sync,
) -> Result<Vec<Vec4>, TryReserveError> {
    let mut out = Vec::new();
    out.try_reserve_exact(raw.len() / channels)?;
    raw.par_chunks_exact(channels)
        .map(|p| {
            let v = texel(p);
            if srgb { Vec4::new(srgb_to_linear(v.x), srgb_to_linear(v.y), srgb_to_linear(v.z), v.w) } else { v }
        })
        .collect_into_vec(&mut out);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{ExtendedColorType, ImageEncoder};

    /// What decoding did before: `into_rgba32f`, then the sRGB curve.
    fn reference(bytes: &[u8], srgb: bool) -> Vec<Vec4> {
        let rgba = image::load_from_memory(bytes).unwrap().into_rgba32f();
        rgba.as_raw()
            .chunks_exact(4)
            .map(|c| {
                let v = Vec4::from_slice(c);
                if srgb { Vec4::new(srgb_to_linear(v.x), srgb_to_linear(v.y), srgb_to_linear(v.z), v.w) } else { v }
            })
            .collect()
    }

    fn png(raw: &[u8], width: u32, height: u32, color: ExtendedColorType) -> Vec<u8> {
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out).write_image(raw, width, height, color).unwrap();
        out
    }

    /// Every sample value of a `channels`-channel image of 8-bit samples, 256 wide.
    fn ramp8(channels: usize) -> Vec<u8> {
        (0..256 * channels).map(|i| ((i / channels + 37 * (i % channels)) % 256) as u8).collect()
    }

    /// Every level-0 texel of `bytes` decoded now is bit for bit the old decoder's.
    fn assert_same_texels(bytes: &[u8], what: &str) {
        for srgb in [true, false] {
            let m = MipMap::decode(bytes, srgb, 1 << 30).unwrap();
            let old = reference(bytes, srgb);
            let (w, h) = m.size();
            assert_eq!(old.len(), (w * h) as usize);
            for (k, o) in old.iter().enumerate() {
                let t = m.texel(0, k as u32 % w, k as u32 / w).unwrap();
                let bits = |v: Vec4| v.to_array().map(f32::to_bits);
                assert_eq!(bits(t), bits(*o), "{what}, srgb {srgb}, texel {k}: {t} vs {o}");
            }
        }
    }

    #[test]
    fn direct_conversion_is_bit_identical_to_into_rgba32f() {
        assert_same_texels(&png(&ramp8(1), 256, 1, ExtendedColorType::L8), "grey");
        assert_same_texels(&png(&ramp8(2), 256, 1, ExtendedColorType::La8), "grey+alpha");
        assert_same_texels(&png(&ramp8(3), 256, 1, ExtendedColorType::Rgb8), "RGB");
        assert_same_texels(&png(&ramp8(4), 256, 1, ExtendedColorType::Rgba8), "RGBA");
        // 16-bit: 65536 grey values (256×256), and RGBA / grey+alpha / RGB samples
        // spread over the range, big-endian as PNG stores them.
        let be = |v: &[u16]| v.iter().flat_map(|s| s.to_be_bytes()).collect::<Vec<u8>>();
        let all: Vec<u16> = (0..=u16::MAX).collect();
        assert_same_texels(&png(&be(&all), 256, 256, ExtendedColorType::L16), "grey 16-bit");
        let spread = |n: usize| (0..n).map(|i| (i * 7919 % 65536) as u16).collect::<Vec<u16>>();
        assert_same_texels(&png(&be(&spread(2 * 4096)), 64, 64, ExtendedColorType::La16), "grey+alpha 16-bit");
        assert_same_texels(&png(&be(&spread(3 * 4096)), 64, 64, ExtendedColorType::Rgb16), "RGB 16-bit");
        assert_same_texels(&png(&be(&spread(4 * 4096)), 64, 64, ExtendedColorType::Rgba16), "RGBA 16-bit");
        // JPEG: colour and grey.
        let mut jpeg = Vec::new();
        let rgb: Vec<u8> = (0..64 * 64 * 3).map(|i| (i * 31 % 256) as u8).collect();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 90)
            .write_image(&rgb, 64, 64, ExtendedColorType::Rgb8)
            .unwrap();
        assert_same_texels(&jpeg, "JPEG");
        let mut jpeg = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 90)
            .write_image(&rgb[..64 * 64], 64, 64, ExtendedColorType::L8)
            .unwrap();
        assert_same_texels(&jpeg, "grey JPEG");
    }

    #[test]
    fn decodes_png_srgb_and_linear() {
        let png = png(&[188, 0, 255, 128, 10, 20, 30, 255], 2, 1, ExtendedColorType::Rgba8);
        let srgb = MipMap::decode(&png, true, 1 << 20).unwrap();
        let t = srgb.texel(0, 0, 0).unwrap();
        assert!((t.x - 0.502_886_5).abs() < 1e-6 && t.y == 0.0 && t.z == 1.0);
        assert!((t.w - 128.0 / 255.0).abs() < 1e-7, "alpha stays linear");
        let linear = MipMap::decode(&png, false, 1 << 20).unwrap();
        assert!((linear.texel(0, 0, 0).unwrap().x - 188.0 / 255.0).abs() < 1e-7);
        assert!(MipMap::decode(b"not an image", true, 1 << 20).is_err());
    }

    #[test]
    fn the_pyramid_is_counted_level_by_level() {
        // 4×4 + 2×2 + 1×1 texels; 5×3 → 2×1 → 1×1; 1×1 alone.
        assert_eq!(pyramid_bytes(4, 4), (16 + 4 + 1) * 16);
        assert_eq!(pyramid_bytes(5, 3), (15 + 2 + 1) * 16);
        assert_eq!(pyramid_bytes(1, 1), 16);
        assert_eq!(pyramid_bytes(8, 1), (8 + 4 + 2 + 1) * 16);
        // As MipMap::new builds it.
        let m = MipMap::new(37, 11, vec![Vec4::ZERO; 37 * 11]);
        let mut texels = 0;
        for level in 0..m.levels() {
            let (mut w, mut h) = (0, 0);
            while m.texel(level, w, 0).is_some() {
                w += 1;
            }
            while m.texel(level, 0, h).is_some() {
                h += 1;
            }
            texels += u64::from(w * h);
        }
        assert_eq!(pyramid_bytes(37, 11), texels * 16);
        // 8192² (the largest common texture) fits 2 GiB; 11500² does not; 22000² is 10.3 GB.
        assert_eq!(pyramid_bytes(8192, 8192), 1_431_655_760);
        assert_eq!(pyramid_bytes(11500, 11500), 2_821_280_512);
        assert_eq!(pyramid_bytes(22000, 22000), 10_325_304_704);
    }

    #[test]
    fn the_header_gives_the_size_and_the_decoder_is_limited() {
        let bytes = png(&[0; 3 * 40 * 30], 40, 30, ExtendedColorType::Rgb8);
        assert_eq!(dimensions(&bytes), Ok((40, 30)));
        assert!(dimensions(b"\x89PNG\r\n\x1a\n").is_err());
        // The decoder refuses to allocate more than it is allowed.
        let e = MipMap::decode(&bytes, false, 100).unwrap_err();
        assert!(e.contains("limit"), "{e}");
        assert!(MipMap::decode(&bytes, false, 1 << 20).is_ok());
    }
}
