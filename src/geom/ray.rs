//! Rays with a parametric range.

use glam::{Vec3, Vec4};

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
///
/// Laid out as two 16-byte halves, (o, t_min) and (d, t_max), as Embree's `RTCRay`
/// begins, and built as two 4-lane vectors ([`Ray::with_range`]): a ray is written in
/// two 16-byte stores, so that the copies that follow (into a branch, onto a queue)
/// read each half, or any field, from one store. Built field by field, a copy that
/// read 8 bytes across two fields' stores waited for both to reach the cache (no store
/// forwarding): 5% of the lecture spheres' render time went to such loads.
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct Ray {
    /// Origin.
    pub o: Vec3,
    /// Start of the valid range.
    pub t_min: f32,
    /// Direction.
    pub d: Vec3,
    /// End of the valid range.
    pub t_max: f32,
}

impl Ray {
    /// A ray over `[0, ∞)`.
    #[inline]
    #[must_use]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Self::with_range(o, d, 0.0, f32::INFINITY)
    }

    /// A ray over `[t_min, t_max]`.
    #[inline]
    #[must_use]
    pub fn with_range(o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Self {
        bytemuck::cast([o.extend(t_min), d.extend(t_max)])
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
    ///
    /// Branch-free: the eight floats are checked as the ray's two 4-lane halves, each
    /// lane against its own bounds `lo ≤ x ≤ hi` (false for NaN), and the masks combined.
    pub fn is_valid(&self) -> bool {
        const M: f32 = MAX_COORDINATE;
        let [a, b]: [Vec4; 2] = bytemuck::cast(*self);
        // a: |o.x|, |o.y|, |o.z| ≤ M; 0 ≤ t_min ≤ f32::MAX (finite, ≥ 0).
        let a_in = (a.cmpge(Vec4::new(-M, -M, -M, 0.0)) & a.cmple(Vec4::new(M, M, M, f32::MAX))).bitmask();
        // b: |d.x|, |d.y|, |d.z| ≤ M; t_min ≤ t_max ≤ ∞.
        let b_in = (b.cmpge(Vec4::new(-M, -M, -M, self.t_min)) & b.cmple(Vec4::new(M, M, M, f32::INFINITY))).bitmask();
        // d ≠ 0: some lane of d is non-zero.
        let d_nonzero = b.cmpne(Vec4::ZERO).bitmask() & 0b0111;
        (a_in == 0b1111) & (b_in == 0b1111) & (d_nonzero != 0)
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
    use crate::geom::rng::SplitMix64;

    /// The check as it was written first, branch by branch: the reference.
    fn is_valid_reference(r: &Ray) -> bool {
        r.o.abs().cmple(Vec3::splat(MAX_COORDINATE)).all()
            && r.d.abs().cmple(Vec3::splat(MAX_COORDINATE)).all()
            && r.d != Vec3::ZERO
            && r.t_min.is_finite()
            && r.t_min >= 0.0
            && !r.t_max.is_nan()
            && r.t_max >= r.t_min
    }

    /// Floats at and around every boundary the check has, of both signs.
    fn edge_values() -> Vec<f32> {
        let m = MAX_COORDINATE;
        let mut v = vec![
            0.0,
            f32::from_bits(1),
            f32::MIN_POSITIVE,
            1.0,
            2.0,
            next_float_down(m),
            m,
            next_float_up(m),
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
            f32::from_bits(0x7fc0_0001),
        ];
        v.extend(v.clone().iter().map(|x| -x));
        v
    }

    #[test]
    fn the_branch_free_check_agrees_with_the_reference() {
        let edges = edge_values();
        let mut rng = SplitMix64(0x5eed);
        let pick = |rng: &mut SplitMix64| -> f32 {
            let r = rng.next_u64();
            match r % 4 {
                0 => edges[(r >> 8) as usize % edges.len()],
                1 => f32::from_bits((r >> 32) as u32),
                2 => ((r >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0) as f32,
                _ => 0.0,
            }
        };
        let (mut valid, mut invalid) = (0, 0);
        for _ in 0..400_000 {
            let mut f = [0.0f32; 8];
            for x in &mut f {
                *x = pick(&mut rng);
            }
            let ray = Ray::with_range(Vec3::new(f[0], f[1], f[2]), Vec3::new(f[3], f[4], f[5]), f[6], f[7]);
            let expected = is_valid_reference(&ray);
            assert_eq!(ray.is_valid(), expected, "{ray:?}");
            if expected { valid += 1 } else { invalid += 1 }
        }
        // Each single field at each edge value, the rest a valid ray.
        let base = Ray::with_range(Vec3::new(1.0, -2.0, 3.0), Vec3::new(0.0, 0.0, -1.0), 0.5, 10.0);
        for field in 0..8 {
            for &e in &edges {
                let mut f = [base.o.x, base.o.y, base.o.z, base.d.x, base.d.y, base.d.z, base.t_min, base.t_max];
                f[field] = e;
                let ray = Ray::with_range(Vec3::new(f[0], f[1], f[2]), Vec3::new(f[3], f[4], f[5]), f[6], f[7]);
                assert_eq!(ray.is_valid(), is_valid_reference(&ray), "field {field} = {e:?}: {ray:?}");
            }
        }
        // Directions with only one non-zero component, of either sign, and ±0.
        for axis in 0..3 {
            for x in [1.0, -1.0, 0.0, -0.0, f32::from_bits(1)] {
                let mut d = Vec3::splat(-0.0);
                d[axis] = x;
                let ray = Ray::new(Vec3::ZERO, d);
                assert_eq!(ray.is_valid(), is_valid_reference(&ray), "{d:?}");
                assert_eq!(ray.is_valid(), x != 0.0, "{d:?}");
            }
        }
        assert!(valid > 10_000 && invalid > 10_000, "{valid} valid, {invalid} invalid");
    }

    #[test]
    fn a_ray_is_its_two_halves_to_the_bit() {
        let bits = |v: Vec4| v.to_array().map(f32::to_bits);
        let (o, d) = (Vec3::new(1.0, -2.0, 3.0), Vec3::new(f32::from_bits(0x7fc0_0001), -0.0, 4.0));
        let r = Ray::with_range(o, d, 0.25, f32::INFINITY);
        assert_eq!([r.o, r.d].map(|v| bits(v.extend(0.0))), [o, d].map(|v| bits(v.extend(0.0))));
        assert_eq!((r.t_min, r.t_max), (0.25, f32::INFINITY));
        let halves: [Vec4; 2] = bytemuck::cast(r);
        assert_eq!(halves.map(bits), [bits(o.extend(0.25)), bits(d.extend(f32::INFINITY))]);
        assert_eq!(size_of::<Ray>(), 32);
        assert_eq!(Ray::new(o, Vec3::X), Ray::with_range(o, Vec3::X, 0.0, f32::INFINITY));
    }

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
