//! Rays with a parametric range.

use glam::Vec3;

/// The largest coordinate, in absolute value, a ray's origin or direction may have:
/// Embree's `FLT_LARGE` (1.844·10¹⁸, "we consider floating point numbers in that range
/// as valid input numbers", `common/math/constants.h` of Embree 3.13 and 4).
///
/// Embree's `RayK::valid()` (`kernels/common/ray.h`) requires `|org.x|, |org.y|,
/// |org.z| ≤ FLT_LARGE`, `|dir.x|, |dir.y|, |dir.z| ≤ FLT_LARGE` and `|tnear|, |tfar| ≤
/// ∞`, and Debian's build keeps the assertion: one ray outside aborts the process
/// (`bvh_intersector_hybrid.cpp:391` for packets, and for single rays too). So
/// [`Ray::is_valid`] bounds every component by this, and both backends answer such a
/// ray with a miss.
pub const MAX_COORDINATE: f32 = 1.844e18;

/// A ray `o + t·d` for `t` in `[t_min, t_max]`.
///
/// `d` need not be unit length; `t` is measured in units of `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin.
    pub o: Vec3,
    /// Direction.
    pub d: Vec3,
    /// Start of the valid range.
    pub t_min: f32,
    /// End of the valid range.
    pub t_max: f32,
}

impl Ray {
    /// A ray over `[0, ∞)`.
    #[inline]
    #[must_use]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray { o, d, t_min: 0.0, t_max: f32::INFINITY }
    }

    /// A ray over `[t_min, t_max]`.
    #[inline]
    #[must_use]
    pub fn with_range(o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Self {
        Ray { o, d, t_min, t_max }
    }

    /// The point at parameter `t`.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + t * self.d
    }

    /// True when every component of the origin and direction is within
    /// ±[`MAX_COORDINATE`] (so finite), the direction is non-zero, `t_min` is finite and
    /// ≥ 0 and the range is not reversed (`t_max` may be +∞). Backends answer "miss" for
    /// other rays without traversing: Embree must never see a ray it asserts on.
    #[inline]
    #[must_use]
    pub fn is_valid(&self) -> bool {
        // `abs() ≤ bound` is false for NaN, so this also rules out NaN and ±∞.
        self.o.abs().cmple(Vec3::splat(MAX_COORDINATE)).all()
            && self.d.abs().cmple(Vec3::splat(MAX_COORDINATE)).all()
            && self.d != Vec3::ZERO
            && self.t_min.is_finite()
            && self.t_min >= 0.0
            && !self.t_max.is_nan()
            && self.t_max >= self.t_min
    }
}

/// The end of an occlusion query's range: `t_max` shortened by a few ulps, so that
/// a surface lying exactly at the end (the light's own geometry, or the target
/// point of a shadow ray) does not count. Embree promises nothing at exactly
/// `tfar`, so both backends query `[t_min, shadow_t_max(t_max)]`.
#[inline]
#[must_use]
pub fn shadow_t_max(t_max: f32) -> f32 {
    if t_max.is_finite() { t_max * (1.0 - 4.0 * f32::EPSILON) } else { t_max }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::float::{next_float_down, next_float_up};

    #[test]
    fn the_bound_is_embrees_flt_large() {
        // `1.844E18f` in C rounds to the same float as this literal in Rust.
        assert_eq!(MAX_COORDINATE.to_bits(), 1.844e18_f32.to_bits());
        assert_eq!(f64::from(MAX_COORDINATE), 1_844_000_021_914_058_752.0);
    }

    #[test]
    fn components_beyond_the_bound_make_a_ray_invalid() {
        let (inside, outside) = (MAX_COORDINATE, next_float_up(MAX_COORDINATE));
        assert!(next_float_down(inside) < inside);
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                let mut v = Vec3::ZERO;
                v[axis] = sign * inside;
                assert!(Ray::new(v, Vec3::Z).is_valid(), "origin {v}");
                assert!(Ray::new(Vec3::ZERO, v).is_valid(), "direction {v}");
                v[axis] = sign * outside;
                assert!(!Ray::new(v, Vec3::Z).is_valid(), "origin {v}");
                assert!(!Ray::new(Vec3::ZERO, v).is_valid(), "direction {v}");
            }
        }
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX] {
            assert!(!Ray::new(Vec3::new(0.0, bad, 0.0), Vec3::Z).is_valid());
            assert!(!Ray::new(Vec3::ZERO, Vec3::new(bad, 0.0, 1.0)).is_valid());
        }
        assert!(!Ray::new(Vec3::ZERO, Vec3::ZERO).is_valid());
        assert!(Ray::with_range(Vec3::ZERO, Vec3::Z, 0.0, f32::INFINITY).is_valid());
        assert!(!Ray::with_range(Vec3::ZERO, Vec3::Z, 2.0, 1.0).is_valid());
        assert!(!Ray::with_range(Vec3::ZERO, Vec3::Z, f32::NAN, 1.0).is_valid());
    }
}
