//! Vector helpers that stay exact where plain f32 formulas overflow or underflow.

use glam::Vec3;

/// `v / |v|`, or zero for a zero or non-finite `v`: as `normalize_or_zero`, but also
/// for vectors whose squared length overflows f32 (components beyond ~1.8·10¹⁹, e.g.
/// the cross product of two edges 5·10⁹ long) or underflows it (below ~10⁻¹⁹, or
/// subnormal once flushed to zero): those are first divided by their largest
/// component. Vectors of ordinary length take `normalize_or_zero`'s path unchanged.
///
/// The usual case is tested first: a squared length within `[f32::MIN_POSITIVE,
/// f32::MAX]` has a finite, positive `1 / √(v·v)`, so `normalize_or_zero` would
/// return `v · (1 / √(v·v))`, non-zero: the same operations, with two comparisons in
/// place of its checks of the reciprocal and of the result.
#[inline]
#[must_use]
pub fn normalize_robust(v: Vec3) -> Vec3 {
    let squared = v.dot(v);
    if (f32::MIN_POSITIVE..=f32::MAX).contains(&squared) {
        return v * (1.0 / squared.sqrt());
    }
    normalize_rare(v)
}

/// [`normalize_robust`] outside its usual case; right for every input (it is the
/// function before the fast path, which the tests compare it with).
#[cold]
#[inline(never)]
fn normalize_rare(v: Vec3) -> Vec3 {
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

    /// The function before its fast path, valid for every input: the reference, bit
    /// for bit.
    fn normalize_reference(v: Vec3) -> Vec3 {
        normalize_rare(v)
    }

    fn same_bits(a: Vec3, b: Vec3) -> bool {
        a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)
    }

    #[test]
    fn the_fast_path_gives_the_references_bits() {
        use crate::geom::rng::SplitMix64;
        let mut rng = SplitMix64(0xab5);
        // Random bit patterns (every exponent, NaN, ∞, subnormals), random vectors at
        // random scales, and vectors whose squared length is near the fast path's ends.
        for i in 0..600_000u32 {
            let r = [rng.next_u64(), rng.next_u64()];
            let v = match i % 3 {
                0 => Vec3::new(
                    f32::from_bits(r[0] as u32),
                    f32::from_bits((r[0] >> 32) as u32),
                    f32::from_bits(r[1] as u32),
                ),
                1 => rng.unit_vector() * f32::from_bits(((r[0] >> 40) as u32 % 254 + 1) << 23 | (r[1] as u32 >> 9)),
                _ => {
                    let edge = [f32::MIN_POSITIVE, f32::MAX][(r[0] & 1) as usize].sqrt();
                    let ulps = (r[1] % 64) as i32 - 32;
                    let s = f32::from_bits((edge.to_bits() as i32 + ulps) as u32);
                    let mut v = Vec3::ZERO;
                    v[(r[0] >> 1) as usize % 3] = if r[0] & 16 == 0 { s } else { -s };
                    v + rng.unit_vector() * s * [0.0, 1e-4, 0.5][(r[0] >> 8) as usize % 3]
                }
            };
            assert!(same_bits(normalize_robust(v), normalize_reference(v)), "{v:?}");
        }
        let m = f32::MAX;
        for v in [
            Vec3::ZERO,
            Vec3::splat(-0.0),
            Vec3::new(m, m, m),
            Vec3::new(-m, 0.0, 0.0),
            Vec3::new(f32::from_bits(1), 0.0, -f32::from_bits(1)),
            Vec3::new(f32::MIN_POSITIVE, 0.0, 0.0),
            Vec3::new(f32::INFINITY, f32::NAN, 0.0),
            Vec3::new(1.0, f32::NEG_INFINITY, 0.0),
            Vec3::new(1.844e19, 1.0, 0.0),
            Vec3::new(1e-20, -1e-20, 1e-20),
        ] {
            assert!(same_bits(normalize_robust(v), normalize_reference(v)), "{v:?}");
        }
    }
}
