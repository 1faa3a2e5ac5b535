//! The surface point of a hit: accurate position, normals and material.
//!
//! The position is recomputed from the primitive rather than taken as o + t·d, whose
//! error grows with the ray's length: from the barycentrics for triangles,
//! p = (1 − u − v)·p₀ + u·p₁ + v·p₂, and reprojected onto the sphere for spheres,
//! p = c + r·n with n = (o + t·d − c)/|o + t·d − c|. The robust offset of
//! [`crate::geom::offset`] relies on this accuracy.
//!
//! Shading normals: the vertex normals of [`crate::scene::Surface::normals`]
//! interpolated with the same barycentrics, n_s = normalize((1 − u − v)·n₀ + u·n₁ + v·n₂),
//! when the surface has them; the geometric normal otherwise; (p − c)/r on spheres.
//!
//! Texture coordinates ([`SurfacePoint::tex_point`]) are only computed for hits on
//! textured materials: the UVs interpolated with the barycentrics, ∂p/∂u and ∂p/∂v of
//! the triangle's UV set 0 (a fallback frame about n_s for zero-area UV triangles), the
//! interpolated tangent, and the footprint. Spheres get u = φ/2π, v = θ/π, with θ from
//! +y (the top of the image at the north pole) and φ = atan2(−z, x).

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use crate::accel::Hit;
use crate::geom::Ray;
use crate::geom::float::gamma;
use crate::geom::offset::{sphere_point_error, triangle_point_error};
use crate::geom::{Instance, Shape};
use crate::scene::Scene;
use crate::shading::texture::{MAX_UV_SETS, TexPoint, fallback_frame, triangle_frame};

/// Where a ray hit, ready to shade.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Position on the surface.
    pub p: Vec3,
    /// Bound on the rounding error of `p`, per coordinate ([`crate::geom::offset`]).
    pub p_error: Vec3,
    /// Unit geometric normal as the hit reports it (not oriented to the ray).
    pub ng: Vec3,
    /// Unit shading normal (any orientation; oriented later by [`crate::shading::Normals`]).
    pub ns: Vec3,
}

impl SurfacePoint {
    /// The surface point of `hit` on `ray` in `scene`.
    #[must_use]
    pub fn new(scene: &Scene, ray: &Ray, hit: &Hit) -> Self {
        if let Some(instance) = scene.instance(hit.geom_id) {
            // On an instance: the point of the prototype in object space, then placed.
            let local = object_hit(instance, hit);
            let sp = SurfacePoint::new(scene, &instance.ray_to_object(ray), &local);
            let (p, p_error) = instance.point_to_world(sp.p, sp.p_error);
            return SurfacePoint { p, p_error, ng: hit.ng, ns: instance.normal_to_world(sp.ns) };
        }
        let p = ray.at(hit.t);
        // o + t·d: pbrt's bound for a point from the ray, γ₇·(|o| + |t·d|) with slack.
        let p_error = gamma(7) * (ray.o.abs() + (hit.t * ray.d).abs());
        let fallback = SurfacePoint { p, p_error, ng: hit.ng, ns: hit.ng };
        match scene.shapes.get(hit.geom_id as usize) {
            Some(Shape::Triangles(mesh)) => {
                let i = hit.prim_id as usize;
                let (Some(&idx), Some([p0, p1, p2])) = (mesh.indices.get(i), mesh.triangle(i)) else {
                    return fallback;
                };
                let (b0, b1, b2) = (1.0 - hit.u - hit.v, hit.u, hit.v);
                let p = b0 * p0 + b1 * p1 + b2 * p2;
                let p_error = triangle_point_error([b0, b1, b2], [p0, p1, p2]);
                let ns = scene
                    .surfaces
                    .get(hit.geom_id as usize)
                    .and_then(|s| s.normals.as_ref())
                    .and_then(|n| {
                        let [a, b, c] = idx.map(|k| n.get(k as usize).copied());
                        Some((b0 * a? + b1 * b? + b2 * c?).normalize_or_zero())
                    })
                    .filter(|n| n.is_finite() && *n != Vec3::ZERO)
                    .unwrap_or(hit.ng);
                SurfacePoint { p, p_error, ng: hit.ng, ns }
            }
            Some(Shape::Spheres(spheres)) => {
                let Some(s) = spheres.get(hit.prim_id as usize) else { return fallback };
                let n = ((ray.o - s.center) + hit.t * ray.d).normalize_or_zero();
                if n == Vec3::ZERO {
                    return fallback;
                }
                SurfacePoint {
                    p: s.center + s.radius * n,
                    p_error: sphere_point_error(s.center, s.radius, n),
                    ng: hit.ng,
                    ns: n,
                }
            }
            None => fallback,
        }
    }
}

impl SurfacePoint {
    /// The texture-space data of `hit` for a ray of unit direction `d` whose cone is
    /// `width` wide there (scene units).
    #[must_use]
    pub fn tex_point(&self, scene: &Scene, hit: &Hit, d: Vec3, width: f32) -> TexPoint {
        if let Some(instance) = scene.instance(hit.geom_id) {
            // On an instance: the prototype's texture data in object space (3D textures
            // follow the instance), the frame and normal then placed in world space.
            let to_object = instance.to_object();
            let local = object_hit(instance, hit);
            let object = SurfacePoint {
                p: to_object.transform_point3(self.p),
                p_error: Vec3::ZERO,
                ng: local.ng,
                ns: instance.normal_to_object(self.ns),
            };
            let d_object = to_object.transform_vector3(d);
            let stretch = d_object.length();
            let mut q = object.tex_point(scene, &local, d_object / stretch, width * stretch);
            let to_world = instance.to_world();
            (q.dpdu, q.dpdv) = (to_world.transform_vector3(q.dpdu), to_world.transform_vector3(q.dpdv));
            q.n = self.ns;
            q.tangent = q.tangent.and_then(|t| {
                let xyz = to_world.transform_vector3(t.truncate()).normalize_or_zero();
                // A mirroring placement flips the bitangent's handedness.
                let w = if instance.mirrors() { -t.w } else { t.w };
                (xyz != Vec3::ZERO).then(|| xyz.extend(w))
            });
            return q;
        }
        let mut q = TexPoint::at(self.p, self.ns);
        // The footprint on the surface stretches by 1/|cos θ| (bounded at grazing angles).
        let width = width / d.dot(self.ng).abs().max(0.01);
        match scene.shapes.get(hit.geom_id as usize) {
            Some(Shape::Triangles(mesh)) => {
                let i = hit.prim_id as usize;
                let (Some(&idx), Some(p)) = (mesh.indices.get(i), mesh.triangle(i)) else { return q };
                let Some(surface) = scene.surfaces.get(hit.geom_id as usize) else { return q };
                let b = [1.0 - hit.u - hit.v, hit.u, hit.v];
                let corners = |set: &[Vec2]| idx.map(|k| set.get(k as usize).copied().unwrap_or(Vec2::ZERO));
                for (slot, set) in q.uv.iter_mut().zip(surface.uvs.iter().take(MAX_UV_SETS)) {
                    if !set.is_empty() {
                        let [a, c, e] = corners(set);
                        *slot = b[0] * a + b[1] * c + b[2] * e;
                    }
                }
                if let Some(set) = surface.uvs.first().filter(|s| !s.is_empty())
                    && let Some((dpdu, dpdv, scale)) = triangle_frame(p, corners(set))
                {
                    (q.dpdu, q.dpdv) = (dpdu, dpdv);
                    q.footprint = width * scale;
                }
                q.tangent = surface.tangents.as_ref().and_then(|t| {
                    let [a, c, e] = idx.map(|k| t.get(k as usize).copied());
                    let (a, c, e) = (a?, c?, e?);
                    let xyz = (b[0] * a + b[1] * c + b[2] * e).truncate();
                    (xyz.is_finite() && xyz != Vec3::ZERO).then(|| xyz.normalize().extend(a.w))
                });
            }
            Some(Shape::Spheres(spheres)) => {
                let Some(s) = spheres.get(hit.prim_id as usize) else { return q };
                let n = (self.p - s.center) / s.radius;
                let theta = n.y.clamp(-1.0, 1.0).acos();
                let phi = (-n.z).atan2(n.x);
                let u = phi / TAU;
                q.uv = [Vec2::new(u - u.floor(), theta / PI); MAX_UV_SETS];
                let (st, ct, sp, cp) = (theta.sin(), theta.cos(), phi.sin(), phi.cos());
                let dpdu = TAU * s.radius * Vec3::new(-st * sp, 0.0, -st * cp);
                let dpdv = PI * s.radius * Vec3::new(ct * cp, -st, -ct * sp);
                if dpdu.length_squared() > 1e-12 * s.radius * s.radius {
                    (q.dpdu, q.dpdv) = (dpdu, dpdv);
                } else {
                    (q.dpdu, q.dpdv) = fallback_frame(n);
                }
                q.footprint = width / (PI * s.radius);
            }
            None => {}
        }
        q
    }
}

/// `hit` on `instance` as a hit on its prototype, in object space.
fn object_hit(instance: &Instance, hit: &Hit) -> Hit {
    Hit { geom_id: instance.shape(), ng: instance.normal_to_object(hit.ng), ..*hit }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::geom::{Sphere, TriangleMesh};
    use crate::scene::Surface;

    fn triangle_scene(normals: Option<Vec<Vec3>>) -> Scene {
        let mesh = TriangleMesh::new(
            vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
            vec![[0, 1, 2]],
        );
        Scene {
            shapes: vec![Shape::Triangles(Arc::new(mesh))],
            surfaces: vec![Surface { normals, ..Surface::default() }],
            ..Scene::default()
        }
    }

    fn hit(t: f32, u: f32, v: f32, ng: Vec3) -> Hit {
        Hit { t, u, v, ng, geom_id: 0, prim_id: 0 }
    }

    #[test]
    fn triangle_points_come_from_barycentrics() {
        let scene = triangle_scene(None);
        // A ray whose o + t·d is off (as a long ray's would be): the barycentrics win.
        let ray = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
        let sp = SurfacePoint::new(&scene, &ray, &hit(1.001, 0.25, 0.5, Vec3::Z));
        assert_eq!(sp.p, Vec3::new(0.25, 0.5, 0.0));
        assert_eq!(sp.ns, Vec3::Z, "flat without vertex normals");
    }

    #[test]
    fn vertex_normals_are_interpolated() {
        let n = vec![Vec3::Z, Vec3::new(1.0, 0.0, 1.0).normalize(), Vec3::Z];
        let scene = triangle_scene(Some(n.clone()));
        let ray = Ray::new(Vec3::new(0.5, 0.0, 1.0), -Vec3::Z);
        let sp = SurfacePoint::new(&scene, &ray, &hit(1.0, 0.5, 0.0, Vec3::Z));
        assert!((sp.ns - (0.5 * n[0] + 0.5 * n[1]).normalize()).length() < 1e-6);
        // Degenerate interpolation (opposite normals) falls back to n_g.
        let scene = triangle_scene(Some(vec![Vec3::Z, -Vec3::Z, Vec3::Z]));
        assert_eq!(SurfacePoint::new(&scene, &ray, &hit(1.0, 0.5, 0.0, Vec3::Z)).ns, Vec3::Z);
    }

    #[test]
    fn sphere_points_are_reprojected() {
        let s = Sphere { center: Vec3::new(1.0, 2.0, 3.0), radius: 2.0 };
        let scene = Scene { shapes: vec![Shape::Spheres(Arc::new(vec![s]))], ..Scene::default() };
        let ray = Ray::new(Vec3::new(1.0, 2.0, 10.0), -Vec3::Z);
        let sp = SurfacePoint::new(&scene, &ray, &hit(5.0001, 0.0, 0.0, Vec3::Z));
        assert_eq!(sp.p, Vec3::new(1.0, 2.0, 5.0));
        assert_eq!(sp.ns, Vec3::Z);
    }
}
