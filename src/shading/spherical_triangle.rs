//! Directions uniform over the solid angle a triangle subtends, by J. Arvo's
//! area-preserving map of the unit square onto a spherical triangle ("Stratified
//! Sampling of Spherical Triangles", SIGGRAPH 1995), set up in f64.
//!
//! Seen from p, the triangle (a, b, c) is the spherical triangle of the unit vectors
//! A, B, C toward its vertices, of solid angle Ω = α + β + γ − π (its angles at A, B,
//! C). The first number picks the sub-triangle (A, B, Ĉ) of area u₀·Ω, Ĉ on the arc
//! AC, the second a point on the arc from B to Ĉ with z = 1 − u₁(1 − Ĉ·B), so that the
//! directions are uniform over Ω and stratified samples of the square stay stratified.
//!
//! A triangle seen under a tiny solid angle (far away, or edge-on) is better sampled
//! by area, where the setup's angle sum loses its digits: callers use this only for Ω
//! in [`SOLID_ANGLE_RANGE`].

use glam::{DVec3, Vec3};

/// The solid angles (sr) this sampling is used for: below, the angle sum α + β + γ − π
/// keeps too few digits and area sampling does as well; above (the point almost in the
/// triangle's plane, Ω near 2π), the map's divisions lose precision.
pub const SOLID_ANGLE_RANGE: std::ops::Range<f64> = 3e-4..6.22;

/// A triangle as seen from a point, with what every sample of it shares: the sine and
/// cosine of its angle α at A, A·B, and C's part orthogonal to A.
#[derive(Clone, Copy, Debug)]
pub struct SphericalTriangle {
    a: DVec3,
    b: DVec3,
    c: DVec3,
    alpha: f64,
    solid_angle: f64,
    sin_alpha: f64,
    cos_alpha: f64,
    a_dot_b: f64,
    /// `orthogonal(c, a)`.
    c_across_a: Option<DVec3>,
}

/// The angle between unit vectors, accurate near 0 and π alike.
fn angle_between(u: DVec3, v: DVec3) -> f64 {
    if u.dot(v) < 0.0 {
        std::f64::consts::PI - 2.0 * ((u + v).length() / 2.0).clamp(-1.0, 1.0).asin()
    } else {
        2.0 * ((v - u).length() / 2.0).clamp(-1.0, 1.0).asin()
    }
}

/// The component of `v` orthogonal to the unit `n`, normalised (`None` when `v` is
/// along `n`).
fn orthogonal(v: DVec3, n: DVec3) -> Option<DVec3> {
    (v - v.dot(n) * n).try_normalize()
}

impl SphericalTriangle {
    /// The triangle `t` seen from `p`; `None` when p lies on a vertex or the directions
    /// are collinear (nothing to sample).
    #[must_use]
    pub fn new(p: Vec3, t: [Vec3; 3]) -> Option<Self> {
        let p = p.as_dvec3();
        let [a, b, c] = t.map(|v| (v.as_dvec3() - p).try_normalize());
        let (a, b, c) = (a?, b?, c?);
        let (n_ab, n_bc, n_ca) =
            (a.cross(b).try_normalize()?, b.cross(c).try_normalize()?, c.cross(a).try_normalize()?);
        let alpha = angle_between(n_ab, -n_ca);
        let beta = angle_between(n_bc, -n_ab);
        let gamma = angle_between(n_ca, -n_bc);
        let solid_angle = alpha + beta + gamma - std::f64::consts::PI;
        if !(solid_angle > 0.0 && solid_angle.is_finite()) {
            return None;
        }
        let (sin_alpha, cos_alpha) = alpha.sin_cos();
        let (a_dot_b, c_across_a) = (a.dot(b), orthogonal(c, a));
        Some(SphericalTriangle { a, b, c, alpha, solid_angle, sin_alpha, cos_alpha, a_dot_b, c_across_a })
    }

    /// Its solid angle Ω (sr).
    #[must_use]
    pub fn solid_angle(&self) -> f64 {
        self.solid_angle
    }

    /// The unit direction `u` ∈ [0, 1)² maps to, uniform over the solid angle.
    #[must_use]
    pub fn sample(&self, u: (f32, f32)) -> Option<DVec3> {
        let Self { a, b, c, alpha, solid_angle, sin_alpha, cos_alpha, a_dot_b, c_across_a } = *self;
        let area = f64::from(u.0) * solid_angle;
        let (s, t) = (area - alpha).sin_cos();
        let (uu, vv) = (t - cos_alpha, s + sin_alpha * a_dot_b);
        let q = ((vv * t - uu * s) * cos_alpha - vv) / ((vv * s + uu * t) * sin_alpha);
        let q = if q.is_finite() { q.clamp(-1.0, 1.0) } else { a.dot(c) };
        let c_hat = q * a + (1.0 - q * q).max(0.0).sqrt() * c_across_a?;
        let z = 1.0 - f64::from(u.1) * (1.0 - c_hat.dot(b));
        let w = z * b + (1.0 - z * z).max(0.0).sqrt() * orthogonal(c_hat, b).unwrap_or(DVec3::ZERO);
        w.try_normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Van Oosterom and Strackee's solid angle of a triangle seen from the origin.
    fn oosterom(t: [Vec3; 3]) -> f64 {
        let [a, b, c] = t.map(|v| v.as_dvec3().normalize());
        2.0 * a.dot(b.cross(c)).abs().atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a))
    }

    /// Whether the ray from the origin along `w` meets `t`, up to `slack` in barycentrics.
    fn inside(t: [Vec3; 3], w: DVec3, slack: f64) -> bool {
        let [a, b, c] = t.map(Vec3::as_dvec3);
        let n = (b - a).cross(c - a);
        let x = w * (a.dot(n) / w.dot(n));
        let area = |p: DVec3, q: DVec3, r: DVec3| (q - p).cross(r - p).dot(n) / n.length_squared();
        [area(x, b, c), area(a, x, c), area(a, b, x)].iter().all(|&l| l >= -slack) && w.dot(n).abs() > 0.0
    }

    const TRIANGLES: [[Vec3; 3]; 4] = [
        [Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, -1.0), Vec3::new(0.0, 1.0, 1.0)],
        [Vec3::new(0.1, 0.3, 5.0), Vec3::new(-0.2, 0.1, 5.2), Vec3::new(0.0, -0.3, 4.8)],
        [Vec3::new(-30.0, 0.2, -30.0), Vec3::new(30.0, 0.2, -30.0), Vec3::new(0.0, 0.2, 40.0)],
        [Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.0, 0.0, 1.5)],
    ];

    #[test]
    fn solid_angle_matches_van_oosterom_and_strackee() {
        for t in TRIANGLES {
            let s = SphericalTriangle::new(Vec3::ZERO, t).unwrap();
            let want = oosterom(t);
            assert!((s.solid_angle() - want).abs() < 1e-9 * want, "{} vs {want}", s.solid_angle());
        }
        // The octant's triangle: Ω = 4π/8.
        let octant = SphericalTriangle::new(Vec3::ZERO, [Vec3::X, Vec3::Y, Vec3::Z]).unwrap();
        assert!((octant.solid_angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(SphericalTriangle::new(Vec3::X, [Vec3::X, Vec3::Y, Vec3::Z]).is_none(), "on a vertex");
        assert!(SphericalTriangle::new(Vec3::ZERO, [Vec3::X, 2.0 * Vec3::X, Vec3::Z]).is_none(), "collinear");
    }

    #[test]
    fn directions_land_in_the_triangle_and_split_its_area_as_the_first_number_says() {
        for t in TRIANGLES {
            let s = SphericalTriangle::new(Vec3::ZERO, t).unwrap();
            let n = 128;
            for i in 0..n {
                for j in 0..n {
                    let u = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                    let w = s.sample(u).expect("a direction");
                    assert!((w.length() - 1.0).abs() < 1e-12);
                    assert!(inside(t, w, 1e-9), "{u:?} → {w} outside");
                }
            }
            // The directions of first number below u₀ fill the sub-triangle (A, B, Ĉ),
            // Ĉ where u₁ → 1 takes them: its solid angle is u₀·Ω.
            let [a, b, _] = t.map(|v| v.as_dvec3().normalize().as_vec3());
            for u0 in [0.1f32, 0.5, 0.9] {
                let c_hat = s.sample((u0, 1.0)).unwrap().as_vec3();
                let sub = oosterom([a, b, c_hat]);
                let want = f64::from(u0) * s.solid_angle();
                assert!((sub - want).abs() < 1e-5 * s.solid_angle(), "u₀ {u0}: {sub} vs {want}");
            }
        }
    }
}
