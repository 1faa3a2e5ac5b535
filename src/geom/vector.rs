//! Vector helpers that stay exact where plain f32 formulas overflow or underflow.

use glam::Vec3;

/// `v / |v|`, or zero for a zero or non-finite `v`: as `normalize_or_zero`, but also
/// for vectors whose squared length overflows f32 (components beyond ~1.8·10¹⁹, e.g.
/// the cross product of two edges 5·10⁹ long) or underflows it (below ~10⁻¹⁹, or
/// subnormal once flushed to zero): those are first divided by their largest
/// component. Vectors of ordinary length take `normalize_or_zero`'s path unchanged.
#[inline]
#[must_use]
pub fn normalize_robust(v: Vec3) -> Vec3 {
    let n = v.normalize_or_zero();
    if n != Vec3::ZERO || !v.is_finite() {
        return n;
    }
    let largest = v.abs().max_element();
    if largest == 0.0 {
        return Vec3::ZERO;
    }
    (v / largest).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::float::assert_vec_ulps;

    #[test]
    fn huge_and_tiny_vectors_normalize() {
        let dir = Vec3::new(3.0, -4.0, 12.0) / 13.0;
        for scale in [1.0, 1e-30, 1e-20, 1e20, 1e30, f32::MAX / 13.0] {
            let v = Vec3::new(3.0, -4.0, 12.0) * scale;
            // Rounding in v, v / largest and the square root: a few ulps.
            assert_vec_ulps(normalize_robust(v), dir, 4, "rounding of the scaled vector and its length");
        }
        assert_eq!(normalize_robust(Vec3::new(0.0, 0.0, f32::from_bits(1))), Vec3::Z);
        assert_eq!(normalize_robust(Vec3::ZERO), Vec3::ZERO);
        assert_eq!(normalize_robust(Vec3::new(f32::INFINITY, 0.0, 0.0)), Vec3::ZERO);
        assert_eq!(normalize_robust(Vec3::new(f32::NAN, 1.0, 0.0)), Vec3::ZERO);
        // An ordinary vector takes glam's path, bit for bit.
        let v = Vec3::new(0.3, 0.1, -2.0);
        assert_eq!(normalize_robust(v), v.normalize_or_zero());
    }
}
