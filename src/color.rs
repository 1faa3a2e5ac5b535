//! Colour: linear RGB, the currency of RGB transport, reflectances and the film.

/// Linear RGB (Rec. 709 primaries, the sRGB gamut), as radiance or reflectance.
pub type Rgb = glam::Vec3;

/// Rec. 709 luminance Y of linear RGB.
#[inline]
#[must_use]
pub fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}
