//! The normals a hit is shaded with, oriented for the ray that arrived.
//!
//! * The geometric normal n_g (from the hit) decides sides: the ray is *entering* when
//!   n_g·d < 0, and secondary rays are offset along ±n_g.
//! * The shading normal n_s (interpolated vertex normals, or (p − c)/r on spheres) is
//!   what the shading models see. It is turned to n_g's side of the ray when the file
//!   has it inverted, and replaced by n_g when it faces away from the ray
//!   (n_s·d ≥ 0, possible where interpolated normals bend past the silhouette).
//! * A direction reflected or refracted about n_s that ends up on the wrong side of the
//!   geometric surface is recomputed about n_g ([`Normals::reflect`], [`Normals::refract`]).

use glam::Vec3;

use super::refraction::{reflect, refract};

/// Normals at a hit, both facing the incoming ray (n·d ≤ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normals {
    /// Unit geometric normal on the ray's side.
    pub ng: Vec3,
    /// Unit shading normal on the ray's side.
    pub ns: Vec3,
    /// n_g·d < 0 for the hit's own n_g: the ray crosses into the surface's inside.
    pub entering: bool,
}

impl Normals {
    /// Orients `ng` (the hit's geometric normal) and `ns` (the shading normal, any
    /// orientation, zero or non-finite for none) for a ray of direction `d`.
    #[must_use]
    pub fn new(ng: Vec3, ns: Vec3, d: Vec3) -> Self {
        let entering = ng.dot(d) < 0.0;
        let ng = if entering { ng } else { -ng };
        let ns = if ns.is_finite() && ns != Vec3::ZERO { ns } else { ng };
        let ns = if ns.dot(ng) < 0.0 { -ns } else { ns };
        let ns = if ns.dot(d) < 0.0 { ns } else { ng };
        Normals { ng, ns, entering }
    }

    /// r = d − 2(d·n_s)n_s, or about n_g when that would leave below the surface.
    #[must_use]
    pub fn reflect(&self, d: Vec3) -> Vec3 {
        let r = reflect(d, self.ns);
        if r.dot(self.ng) > 0.0 { r } else { reflect(d, self.ng) }
    }

    /// Snell's law about n_s with η = n₂/n₁ (about n_g when the result would stay on
    /// the incident side); `None` under total internal reflection.
    #[must_use]
    pub fn refract(&self, d: Vec3, eta: f32) -> Option<Vec3> {
        match refract(d, self.ns, eta) {
            Some(t) if t.dot(self.ng) < 0.0 || self.ns == self.ng => Some(t),
            _ => refract(d, self.ng, eta),
        }
    }

    /// Whether light arriving from the unit direction `wi` reaches the side the ray came
    /// from: above both the geometric and the shading surface.
    #[inline]
    #[must_use]
    pub fn sees(&self, wi: Vec3) -> bool {
        self.ng.dot(wi) > 0.0 && self.ns.dot(wi) > 0.0
    }

    /// cosθ₁ = −d·n_s, the incidence cosine the shading models use (> 0).
    #[must_use]
    pub fn cos_theta(&self, d: Vec3) -> f32 {
        (-d.dot(self.ns)).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_face_the_ray() {
        let d = -Vec3::Y;
        let front = Normals::new(Vec3::Y, Vec3::Y, d);
        assert!(front.entering && front.ng == Vec3::Y && front.ns == Vec3::Y);
        let back = Normals::new(-Vec3::Y, -Vec3::Y, d);
        assert!(!back.entering && back.ng == Vec3::Y && back.ns == Vec3::Y);
    }

    #[test]
    fn inverted_shading_normals_are_flipped_to_the_geometric_side() {
        let n = Normals::new(Vec3::Y, Vec3::new(0.1, -1.0, 0.0).normalize(), -Vec3::Y);
        assert!(n.ns.y > 0.0 && (n.ns - Vec3::new(-0.1, 1.0, 0.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn back_facing_shading_normals_fall_back_to_geometric() {
        // A grazing ray that the shading normal faces away from.
        let d = Vec3::new(1.0, -0.1, 0.0).normalize();
        let ns = Vec3::new(0.5, 0.5, 0.0).normalize();
        let n = Normals::new(Vec3::Y, ns, d);
        assert_eq!(n.ns, Vec3::Y);
        assert!(n.cos_theta(d) > 0.0);
        assert_eq!(Normals::new(Vec3::Y, Vec3::ZERO, d).ns, Vec3::Y);
        assert_eq!(Normals::new(Vec3::Y, Vec3::NAN, d).ns, Vec3::Y);
    }

    #[test]
    fn reflections_stay_above_the_geometric_surface() {
        let d = Vec3::new(1.0, -0.2, 0.0).normalize();
        // A shading normal tilted toward the ray would send r below the plane.
        let n = Normals::new(Vec3::Y, Vec3::new(-0.6, 1.0, 0.0).normalize(), d);
        assert!(n.ns != Vec3::Y);
        let r = n.reflect(d);
        assert!(r.dot(Vec3::Y) > 0.0);
        assert!((n.reflect(-Vec3::Y) - Vec3::Y).length() < 1e-6 || n.reflect(-Vec3::Y).y > 0.0);
        let t = n.refract(d, 1.5).unwrap();
        assert!(t.dot(Vec3::Y) < 0.0);
    }
}
