//! The rays an instanced scene answers: valid in world space ([`Ray::is_valid`]) and,
//! as far as one bound over all its instances tells, in every instance's object space.
//!
//! Embree transforms a ray into an instance's space itself and asserts there too
//! (`bvh_intersector1.cpp:59` on this build: a world ray from x = 10⁶ into an instance
//! scaled by 2·10⁻¹³ reaches 5·10¹⁸ and aborts the process). It cannot be told to skip
//! one instance, so a ray that some instance could carry beyond ±[`MAX_COORDINATE`]
//! is answered as a miss whole, by both backends alike.

use crate::geom::{Instance, MAX_COORDINATE, Ray};

/// How far the instances' inverse transforms can carry a point or a direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectRange {
    /// The largest ∞-norm (largest row sum of |aᵢⱼ|) of an instance's world-to-object
    /// linear part: `|M·v|∞ ≤ scale·|v|∞`.
    scale: f64,
    /// The largest |component| of an instance's world-to-object translation.
    offset: f64,
}

/// The limit on object-space components: [`MAX_COORDINATE`] less a margin of 2⁻¹⁶ for
/// the rounding of Embree's own inverse and transform, a few ulps.
const LIMIT: f64 = MAX_COORDINATE as f64 * (1.0 - 1.0 / 65536.0);

impl ObjectRange {
    /// The range of `instances`, `None` for none (nothing to check beyond world space).
    #[must_use]
    pub fn of(instances: &[Instance]) -> Option<ObjectRange> {
        instances.iter().map(|i| i.to_object()).fold(None, |range, m| {
            let a = m.matrix3;
            let rows = (0..3)
                .map(|r| f64::from(a.x_axis[r].abs()) + f64::from(a.y_axis[r].abs()) + f64::from(a.z_axis[r].abs()));
            let scale = rows.fold(0.0, f64::max);
            let offset = f64::from(m.translation.abs().max_element());
            let r = range.unwrap_or(ObjectRange { scale: 0.0, offset: 0.0 });
            Some(ObjectRange { scale: r.scale.max(scale), offset: r.offset.max(offset) })
        })
    }

    /// Whether every point within ±`reach` (per component) stays within the limit in
    /// every instance's space.
    #[must_use]
    pub fn admits_points(&self, reach: f64) -> bool {
        self.scale * reach + self.offset <= LIMIT
    }

    /// The largest factor by which an instance's inverse transform scales a vector.
    #[must_use]
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The largest |component| a point within ±`reach` may reach in some instance's space.
    #[must_use]
    pub fn carries(&self, reach: f64) -> f64 {
        self.scale * reach + self.offset
    }

    /// Whether `ray` (valid in world space) stays valid in every instance's space.
    #[inline]
    #[must_use]
    pub fn admits(&self, ray: &Ray) -> bool {
        self.admits_points(f64::from(ray.o.abs().max_element()))
            && self.scale * f64::from(ray.d.abs().max_element()) <= LIMIT
    }
}

#[cfg(test)]
mod tests {
    use glam::{Affine3A, Vec3};

    use super::*;

    #[test]
    fn the_range_bounds_every_instance() {
        assert_eq!(ObjectRange::of(&[]), None);
        let small = Instance::new(0, Affine3A::from_scale(Vec3::splat(2e-12))).unwrap();
        let moved = Instance::new(0, Affine3A::from_translation(Vec3::new(0.0, -3e17, 0.0))).unwrap();
        // Scaled by 1/2e-12 = 5e11: a point at 3.6e6 lands at 1.8e18.
        let r = ObjectRange::of(&[small]).unwrap();
        assert!(r.admits(&Ray::new(Vec3::new(3.6e6, 0.0, 0.0), Vec3::X)));
        assert!(!r.admits(&Ray::new(Vec3::new(3.7e6, 0.0, 0.0), Vec3::X)));
        assert!(!r.admits(&Ray::new(Vec3::ZERO, Vec3::new(0.0, 0.0, 4e6))));
        // Both: the largest scale and the largest offset, together.
        let both = ObjectRange::of(&[small, moved]).unwrap();
        assert!(both.admits_points(2.8e6) && !both.admits_points(3.2e6));
        // Moved by 3e17: a point at 1.6e18 lands beyond 1.8e18 in its space.
        assert!(!ObjectRange::of(&[moved]).unwrap().admits_points(1.6e18));
        assert!(ObjectRange::of(&[moved]).unwrap().admits_points(1.5e18));
    }
}
