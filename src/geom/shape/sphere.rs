//! Analytic spheres, and the surface point and texture data of a hit on one.

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use super::Hit;
use super::surface::{MAX_UV_SETS, SurfacePoint, TexPoint, fallback_frame, surface_footprint};
use crate::geom::offset::sphere_point_error;
use crate::geom::{Aabb, Ray};

/// An analytic sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Center.
    pub center: Vec3,
    /// Radius, > 0.
    pub radius: f32,
}

impl Sphere {
    /// True when the center is finite and the radius finite and positive.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.center.is_finite() && self.radius.is_finite() && self.radius > 0.0
    }

    /// The sphere's bounding box.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        Aabb { min: self.center - Vec3::splat(self.radius), max: self.center + Vec3::splat(self.radius) }
    }
}

impl Sphere {
    /// The surface point of `hit` from `ray`: o + t·d reprojected onto the sphere,
    /// its error bound, and the normal (p − c)/r for shading.
    #[must_use]
    pub fn surface_point(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let n = ((ray.o - self.center) + hit.t * ray.d).normalize_or_zero();
        if n == Vec3::ZERO {
            return SurfacePoint::on_ray(ray, hit);
        }
        SurfacePoint {
            p: self.center + self.radius * n,
            p_error: sphere_point_error(self.center, self.radius, n),
            ng: hit.ng,
            ns: n,
        }
    }

    /// The texture-space data at `sp` for a ray of unit direction `d` whose cone is
    /// `width` wide there: u = φ/2π, v = θ/π (θ from +y), the frame ∂p/∂u, ∂p/∂v (a
    /// fallback frame at the poles) and the footprint.
    #[must_use]
    pub fn tex_point(&self, sp: &SurfacePoint, d: Vec3, width: f32) -> TexPoint {
        let mut q = TexPoint::at(sp.p, sp.ns);
        let width = surface_footprint(width, d, sp.ng);
        let n = (sp.p - self.center) / self.radius;
        let theta = n.y.clamp(-1.0, 1.0).acos();
        let phi = (-n.z).atan2(n.x);
        let u = phi / TAU;
        q.uv = [Vec2::new(u - u.floor(), theta / PI); MAX_UV_SETS];
        let (st, ct, sp, cp) = (theta.sin(), theta.cos(), phi.sin(), phi.cos());
        let dpdu = TAU * self.radius * Vec3::new(-st * sp, 0.0, -st * cp);
        let dpdv = PI * self.radius * Vec3::new(ct * cp, -st, -ct * sp);
        if dpdu.length_squared() > 1e-12 * self.radius * self.radius {
            (q.dpdu, q.dpdv) = (dpdu, dpdv);
        } else {
            (q.dpdu, q.dpdv) = fallback_frame(n);
        }
        q.footprint = width / (PI * self.radius);
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_points_are_reprojected() {
        let s = Sphere { center: Vec3::new(1.0, 2.0, 3.0), radius: 2.0 };
        let ray = Ray::new(Vec3::new(1.0, 2.0, 10.0), -Vec3::Z);
        let hit = Hit { t: 5.0001, u: 0.0, v: 0.0, ng: Vec3::Z, geom_id: 0, prim_id: 0 };
        let sp = s.surface_point(&ray, &hit);
        assert_eq!(sp.p, Vec3::new(1.0, 2.0, 5.0));
        assert_eq!(sp.ns, Vec3::Z);
    }

    #[test]
    fn sphere_uvs_start_at_the_north_pole() {
        let s = Sphere { center: Vec3::ZERO, radius: 1.0 };
        let at = |p: Vec3| s.tex_point(&SurfacePoint { p, p_error: Vec3::ZERO, ng: p, ns: p }, -p, 0.0).uv[0];
        // θ from +y: the equator is v = ½; φ = atan2(−z, x): +x is u = 0, −z is u = ¼.
        assert!((at(Vec3::X) - Vec2::new(0.0, 0.5)).length() < 1e-6);
        assert!((at(-Vec3::Z) - Vec2::new(0.25, 0.5)).length() < 1e-6);
        assert!(at(Vec3::Y).y.abs() < 1e-6);
    }
}
