//! Colour: linear RGB, the currency of RGB transport, reflectances and the film.

/// Linear RGB (Rec. 709 primaries, the sRGB gamut), as radiance or reflectance.
pub type Rgb = glam::Vec3;
