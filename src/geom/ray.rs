//! Rays with a parametric range.

use glam::Vec3;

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

    /// True when every component is finite (`t_max` may be +∞), the direction is
    /// non-zero and the range is not reversed. Backends answer "miss" for other rays
    /// without traversing (Embree must never see NaN or Inf rays).
    #[inline]
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.o.is_finite()
            && self.d.is_finite()
            && self.d != Vec3::ZERO
            && self.t_min.is_finite()
            && self.t_min >= 0.0
            && !self.t_max.is_nan()
            && self.t_max >= self.t_min
    }
}
