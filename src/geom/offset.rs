//! Spawning secondary rays without "shadow acne" (self-intersection).
//!
//! A hit point computed in floating point lies a little off its surface, on either
//! side; a ray leaving it may hit the same surface again at t ≈ 0. Two cures, chosen by
//! [`AcneMethod`]:
//!
//! * **Epsilon** (the lecture's "bias"): the origin stays on the surface and the ray
//!   accepts hits only at t > ε (`t_min = ε`). Simple, but ε has units: too small for
//!   large coordinates (acne), too large for small ones (light leaks, missed contacts).
//! * **Robust** (the default): C. Wächter, N. Binder, "A Fast and Robust Method for
//!   Avoiding Self-Intersection", Ray Tracing Gems, ch. 6, 2019. The origin is moved
//!   off the surface along the geometric normal n_g by a fixed number of ulps of each
//!   coordinate (integer arithmetic on the float bits, so the offset scales with the
//!   coordinate's magnitude), and by a fixed small distance near the world origin
//!   where ulps become tiny; the ray then starts at `t_min = 0`. The hit point must
//!   be the accurate one: recomputed from barycentrics for triangles
//!   (`(1 − u − v)·p₀ + u·p₁ + v·p₂`), or reprojected onto the sphere.
//!
//!   W&B offset each coordinate by ⌊256·nᵢ⌋ ulps of itself (we use 16: see
//!   [`OFFSET_INT_SCALE`]), so the rounding error of a coordinate whose normal
//!   component is below 1/16 is not covered: on a sliver
//!   triangle nearly perpendicular to an axis, with large coordinates along the others,
//!   the error projected on n can exceed the offset. So the point is first pushed by
//!   its error bound, as pbrt does (M. Pharr, W. Jakob, G. Humphreys, "Physically
//!   Based Rendering", 4th ed., §6.8.6 `OffsetRayOrigin`): by δ = Σᵢ|nᵢ|·δpᵢ along n,
//!   rounded away from the surface, with δp = γ₇·Σₖ|bₖpₖ| for triangles (§6.8.5). For
//!   ordinary triangles δ is ~100× below W&B's offset and changes nothing.

use std::cell::Cell;
use std::fmt;

use glam::{Vec3, Vec3A};

use super::float::{gamma, next_float_down, next_float_up};
use super::{Ray, shadow_t_max};

/// Shadow-acne avoidance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AcneMethod {
    /// Scale-invariant offset of the origin along the geometric normal, in integer ulp
    /// space (Wächter & Binder, Ray Tracing Gems ch. 6).
    #[default]
    Robust,
    /// The lecture's bias: accept hits only at t > ε.
    Epsilon(f32),
}

/// `robust`, or the epsilon as a number (read back by its `FromStr`, in
/// `scene::settings`).
impl fmt::Display for AcneMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AcneMethod::Robust => f.write_str("robust"),
            AcneMethod::Epsilon(eps) => write!(f, "{eps}"),
        }
    }
}

/// Below this magnitude a coordinate is offset by a fixed distance, not in ulps
/// (Wächter & Binder's `origin()`).
pub const OFFSET_ORIGIN: f32 = 1.0 / 32.0;
/// The fixed offset near the origin, per unit of the normal (`float_scale()`).
pub const OFFSET_FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// Ulps per unit of the normal elsewhere (`int_scale()`): 16, not the paper's 256.
///
/// The point is first pushed off by its own error bound ([`offset_by_error`]), so the
/// ulps here only have to cover the intersector's error in t. 256 ulps of a coordinate
/// is a quarter of a unit 10⁴ from the origin: a unit sphere there got visible acne
/// and a sphere of radius 0.1 lost most of its shadow (`tests/stability.rs`, scene
/// 10⁻⁴ and 10⁻⁵ of its distance). With 16 the whole sweep (scales 10⁻⁴…10⁶, up to
/// 10⁶ from the origin) and the re-intersection test of triangles of magnitude
/// 10^U(−8, 8) are clean on both backends; 4 is not (Embree re-hits at t = 0).
pub const OFFSET_INT_SCALE: f32 = 16.0;

/// Wächter & Binder's `offset_ray(p, n)`: `p` moved to the side `n` points to.
///
/// Per coordinate i, with n_i the (unit) normal's component:
/// * |pᵢ| < 1/32: pᵢ + n_i/65536;
/// * otherwise: pᵢ moved by ⌊16·n_i⌋ ulps away from or toward zero, as n_i's sign
///   says (integer addition on the bits of pᵢ).
///
/// `n` should be unit length and point to the side the new ray leaves toward.
#[inline]
#[must_use]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    offset_ray_origin_near(p, n, OFFSET_FLOAT_SCALE)
}

/// [`offset_ray_origin`] with `near` instead of 1/65536 as the offset per unit normal
/// of coordinates under 1/32.
#[inline]
#[must_use]
pub fn offset_ray_origin_near(p: Vec3, n: Vec3, near: f32) -> Vec3 {
    let offset = |p: f32, n: f32| -> f32 {
        if p.abs() < OFFSET_ORIGIN {
            return p + near * n;
        }
        // `as` truncates toward zero, as the paper's int conversion does.
        let of_i = (OFFSET_INT_SCALE * n) as i32;
        let bits = p.to_bits() as i32;
        let moved = if p < 0.0 { bits.wrapping_sub(of_i) } else { bits.wrapping_add(of_i) };
        f32::from_bits(moved as u32)
    };
    Vec3::new(offset(p.x, n.x), offset(p.y, n.y), offset(p.z, n.z))
}

/// The normal `ng` turned to the side `w` points to: `ng` if `ng·w ≥ 0`, else `−ng`.
#[inline]
#[must_use]
pub fn face_toward(ng: Vec3, w: Vec3) -> Vec3 {
    if ng.dot(w) >= 0.0 { ng } else { -ng }
}

/// pbrt-v4's `OffsetRayOrigin`: `p` pushed along `n` by δ = Σᵢ|nᵢ|·`p_error`ᵢ, each
/// coordinate then rounded one float further in nᵢ's direction.
#[inline]
#[must_use]
pub fn offset_by_error(p: Vec3, p_error: Vec3, n: Vec3) -> Vec3 {
    let delta = n.abs().dot(p_error);
    if delta == 0.0 {
        return p;
    }
    let q = p + delta * n;
    let away = |q: f32, n: f32| {
        if n > 0.0 {
            next_float_up(q)
        } else if n < 0.0 {
            next_float_down(q)
        } else {
            q
        }
    };
    Vec3::new(away(q.x, n.x), away(q.y, n.y), away(q.z, n.z))
}

/// The robust origin: [`offset_by_error`] then [`offset_ray_origin`], on the side of
/// the unit normal `n`.
///
/// One change to Wächter & Binder: their fixed near-origin offset of 1/65536 has
/// units, so a scene that fits inside the origin's box of 1/32 (a model in metres
/// scaled to 10⁻⁴) gets offsets comparable to its own size, and shadow edges move.
/// Here the near-origin offset is 1/65536 · min(1, 32·m), m the magnitude of the
/// point's inputs (the larger of its own largest coordinate and that of the vertices,
/// recovered from the error bound as |δp|/γ₇): unchanged for anything that reaches
/// 1/32 from the origin, and shrinking with the scene below that, so the method stays
/// scale-invariant at every scale.
#[inline(always)]
#[must_use]
pub fn robust_origin(p: Vec3, p_error: Vec3, n: Vec3) -> Vec3 {
    let magnitude = p.abs().max_element().max(p_error.max_element() / gamma(7));
    let near = OFFSET_FLOAT_SCALE * (magnitude / OFFSET_ORIGIN).min(1.0);
    // Never below what the coordinate's own rounding could hide: 16 ulps of m.
    let near = near.max(OFFSET_INT_SCALE * magnitude * f32::EPSILON).max(f32::MIN_POSITIVE);
    offset_ray_origin_near(offset_by_error(p, p_error, n), n, near)
}

/// Error bound of a point computed from barycentrics b on the triangle (p₀, p₁, p₂):
/// δp = γ₇·(|b₀p₀| + |b₁p₁| + |b₂p₂|) per coordinate (pbrt-v4 §6.8.5).
#[inline]
#[must_use]
pub fn triangle_point_error(b: [f32; 3], p: [Vec3; 3]) -> Vec3 {
    gamma(7) * ((b[0] * p[0]).abs() + (b[1] * p[1]).abs() + (b[2] * p[2]).abs())
}

/// Error bound of the point c + r·n reprojected onto a sphere: δp = γ₅·(|c| + |r·n|)
/// per coordinate (pbrt-v4 §6.8.5 uses γ₅·|p| for a sphere at the origin).
#[inline]
#[must_use]
pub fn sphere_point_error(center: Vec3, radius: f32, n: Vec3) -> Vec3 {
    gamma(5) * (center.abs() + (radius * n).abs())
}

/// A ray leaving the surface point `p` (rounding error bound `p_error`, unit geometric
/// normal `ng` in either orientation) in direction `d`, unbounded.
///
/// Robust: origin [`robust_origin`]`(p, p_error, ±ng)` on `d`'s side, `t_min = 0`.
/// Epsilon(ε): origin `p`, `t_min = ε` (in units of `d`; world units for unit `d`).
#[inline]
#[must_use]
pub fn spawn_ray(p: Vec3, p_error: Vec3, ng: Vec3, d: Vec3, acne: AcneMethod) -> Ray {
    SpawnPoint::new(p, p_error, ng, acne).ray(d)
}

/// A shadow ray from the surface point `p` (error bound `p_error`, unit geometric
/// normal `ng`) to the point `target`, with a unit direction and `t_max` just short of
/// the target ([`shadow_t_max`]), so that `t` is a distance. `None` when the target is
/// no farther than the method's start (the two points coincide, or lie within ε).
#[inline]
#[must_use]
pub fn spawn_ray_to(p: Vec3, p_error: Vec3, ng: Vec3, target: Vec3, acne: AcneMethod) -> Option<Ray> {
    SpawnPoint::new(p, p_error, ng, acne).ray_to(target)
}

/// One surface point that rays leave: [`spawn_ray`] and [`spawn_ray_to`] with each
/// side's robust origin computed once, on first use, and shared by every ray that
/// leaves on that side (a shading point's shadow rays and its reflected ray, say).
/// Those functions are this, for one ray.
///
/// Its vectors are kept 16 bytes wide ([`Vec3A`]): written in one store each, they are
/// read back from one store when the point is copied (into a shading record) and
/// used. As 12-byte fields, written in an 8- and a 4-byte store, the copy read 8
/// bytes across two of them and waited for both to reach the cache (no store
/// forwarding).
#[derive(Clone, Debug)]
pub struct SpawnPoint {
    p: Vec3A,
    p_error: Vec3A,
    ng: Vec3A,
    acne: AcneMethod,
    /// The robust origins on the side `ng` points to and on the other, once computed.
    origins: [Cell<Option<Vec3A>>; 2],
}

impl SpawnPoint {
    /// The point `p` (error bound `p_error`, unit geometric normal `ng` in either
    /// orientation) with the acne method `acne`.
    #[inline]
    #[must_use]
    pub fn new(p: Vec3, p_error: Vec3, ng: Vec3, acne: AcneMethod) -> Self {
        SpawnPoint {
            p: p.into(),
            p_error: p_error.into(),
            ng: ng.into(),
            acne,
            origins: [Cell::new(None), Cell::new(None)],
        }
    }

    /// The surface point itself.
    #[inline]
    #[must_use]
    pub fn point(&self) -> Vec3 {
        self.p.into()
    }

    /// The origin and `t_min` of a ray leaving toward `w`'s side. Inlined: out of line,
    /// `w` goes through memory and is read back while its stores are in flight.
    #[inline(always)]
    fn origin(&self, w: Vec3) -> (Vec3, f32) {
        match self.acne {
            AcneMethod::Robust => {
                // `face_toward`'s side: that of `ng` when ng·w ≥ 0, the other otherwise
                // (NaN included).
                let ng = Vec3::from(self.ng);
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                let side = usize::from(!(ng.dot(w) >= 0.0));
                let cached = &self.origins[side];
                let o = cached.get().unwrap_or_else(|| {
                    let o = robust_origin(self.p.into(), self.p_error.into(), face_toward(ng, w)).into();
                    cached.set(Some(o));
                    o
                });
                (o.into(), 0.0)
            }
            AcneMethod::Epsilon(eps) => (self.p.into(), eps),
        }
    }

    /// [`spawn_ray`] from this point in direction `d`.
    #[inline]
    #[must_use]
    pub fn ray(&self, d: Vec3) -> Ray {
        let (o, t_min) = self.origin(d);
        Ray::with_range(o, d, t_min, f32::INFINITY)
    }

    /// [`spawn_ray_to`] from this point to `target`.
    #[inline]
    #[must_use]
    pub fn ray_to(&self, target: Vec3) -> Option<Ray> {
        let (o, t_min) = self.origin(target - Vec3::from(self.p));
        let to = target - o;
        let distance = to.length();
        if distance.is_nan() || distance <= t_min || distance.is_infinite() {
            return None;
        }
        Some(Ray::with_range(o, to / distance, t_min, shadow_t_max(distance)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_moves_by_ulps_and_near_origin_by_a_constant() {
        // 16·n ulps per coordinate, in the direction of n.
        let p = Vec3::new(1.0, -2.0, 1000.0);
        let q = offset_ray_origin(p, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(q.x.to_bits(), 1f32.to_bits() + 16);
        assert_eq!((q.y, q.z), (-2.0, 1000.0));
        let q = offset_ray_origin(p, Vec3::new(0.0, -1.0, -0.5));
        assert_eq!(q.y.to_bits(), (-2f32).to_bits() + 16, "away from zero for a negative coordinate");
        assert_eq!(q.z.to_bits(), 1000f32.to_bits() - 8);
        // Near zero the ulps vanish; a fixed 1/65536 per unit normal takes over.
        let q = offset_ray_origin(Vec3::ZERO, Vec3::Z);
        assert_eq!(q, Vec3::new(0.0, 0.0, 1.0 / 65536.0));
    }

    #[test]
    fn near_origin_offset_shrinks_with_a_tiny_scene() {
        // A point on a triangle whose vertices reach 1 from the origin: W&B's 1/65536.
        let err = triangle_point_error([0.5, 0.25, 0.25], [Vec3::X, Vec3::Y, Vec3::Z]);
        let q = robust_origin(Vec3::new(0.01, 0.0, 0.0), Vec3::ZERO, Vec3::Y);
        assert_eq!(q.y, 1.0 / 65536.0 * (0.01 * 32.0), "p alone says the scene is 1/100");
        let q = robust_origin(Vec3::ZERO, err, Vec3::Y);
        assert!(q.y >= 1.0 / 65536.0 && q.y < 1.01 / 65536.0, "{}", q.y);
        // The triangle scaled by 10⁻³ and 10⁻⁴, both inside the origin's box: the
        // offset scales with the scene.
        let small = robust_origin(Vec3::ZERO, err * 1e-3, Vec3::Y);
        let tiny = robust_origin(Vec3::ZERO, err * 1e-4, Vec3::Y);
        assert!((small.y - 1.0 / 65536.0 * 0.5e-3 * 32.0).abs() < 1e-3 * small.y, "{}", small.y);
        assert!((tiny.y / small.y - 0.1).abs() < 1e-4, "{} vs {}", tiny.y, small.y);
        // At the origin with no extent at all, still a positive step to the right side.
        assert!(robust_origin(Vec3::ZERO, Vec3::ZERO, -Vec3::Y).y < 0.0);
    }

    #[test]
    fn spawned_rays_start_on_their_side() {
        let p = Vec3::new(3.0, 5.0, 7.0);
        let ng = Vec3::Y;
        let up = spawn_ray(p, Vec3::ZERO, ng, Vec3::new(0.3, 1.0, 0.0).normalize(), AcneMethod::Robust);
        assert!(up.o.y > p.y && up.t_min == 0.0);
        let down = spawn_ray(p, Vec3::ZERO, ng, -Vec3::Y, AcneMethod::Robust);
        assert!(down.o.y < p.y);
        let eps = spawn_ray(p, Vec3::ZERO, ng, Vec3::Y, AcneMethod::Epsilon(1e-4));
        assert_eq!((eps.o, eps.t_min), (p, 1e-4));
        let shadow = spawn_ray_to(p, Vec3::ZERO, ng, Vec3::new(3.0, 9.0, 7.0), AcneMethod::Robust).unwrap();
        assert!((shadow.d - Vec3::Y).length() < 1e-6);
        assert!(shadow.t_max < 4.0 && shadow.t_max > 4.0 - 1e-3);
        assert!(spawn_ray_to(p, Vec3::ZERO, ng, p, AcneMethod::Epsilon(1e-3)).is_none());
    }

    #[test]
    fn a_reused_spawn_point_gives_the_bits_of_a_fresh_one() {
        let mut rng = crate::geom::SplitMix64(7);
        for k in 0..2000 {
            let scale = 10f32.powi(k % 13 - 6);
            let p = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * scale;
            let err = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * scale * 1e-6;
            let ng = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
            let acne = if k % 3 == 0 { AcneMethod::Epsilon(1e-4) } else { AcneMethod::Robust };
            let at = SpawnPoint::new(p, err, ng, acne);
            // Several rays per point, on both sides, each cached origin used again.
            for _ in 0..4 {
                let d = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5).normalize();
                let target = p + d * scale * 3.0 * rng.next_f32();
                let bits =
                    |r: Ray| [r.o.to_array(), r.d.to_array(), [r.t_min, r.t_max, 0.0]].map(|a| a.map(f32::to_bits));
                assert_eq!(bits(at.ray(d)), bits(spawn_ray(p, err, ng, d, acne)), "{p} {d}");
                assert_eq!(
                    at.ray_to(target).map(bits),
                    spawn_ray_to(p, err, ng, target, acne).map(bits),
                    "{p} {target}"
                );
            }
            assert_eq!(at.ray_to(p).map(|r| r.o), spawn_ray_to(p, err, ng, p, acne).map(|r| r.o));
        }
    }
}
