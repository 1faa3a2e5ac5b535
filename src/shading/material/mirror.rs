//! A perfect mirror (Rendering Algorithms, "Mirror reflection"): L(x, d) = kₛ·Lᵢ(x, r)
//! with r = d − 2(d·n)n, traced recursively up to the render's `max_depth`. The same
//! lobe serves [`super::Phong::mirror`] (Whitted's kₛ on the
//! reflected ray of a shiny surface).
//!
//! Scene files: `model = "mirror"`, `reflectance = [0.9, 0.9, 0.9]` (kₛ per channel).

use glam::Vec3;

use super::super::normals::Normals;
use crate::color::Rgb;

/// A perfect mirror of reflectance kₛ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// kₛ, per channel.
    pub reflectance: Rgb,
}

/// One traced direction with its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lobe {
    /// Unit direction of the new ray.
    pub dir: Vec3,
    /// Factor on the radiance it brings back (kₛ, F, 1 − F, tints, …).
    pub weight: Rgb,
}

/// The mirror lobe of reflectance `ks` for a ray of direction `d`: r about the shading
/// normal ([`Normals::reflect`]), weight kₛ.
#[inline]
#[must_use]
pub fn mirror(normals: &Normals, d: Vec3, ks: Rgb) -> Lobe {
    Lobe { dir: normals.reflect(d), weight: ks }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_reflects_with_its_reflectance() {
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        let lobe = mirror(&Normals::new(Vec3::Y, Vec3::Y, d), d, Rgb::new(0.9, 0.8, 0.7));
        assert!((lobe.dir - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-7);
        assert_eq!(lobe.weight, Rgb::new(0.9, 0.8, 0.7));
    }
}
