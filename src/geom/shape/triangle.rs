//! Indexed triangle meshes, and the surface point and texture data of a hit on one.

use glam::{Vec2, Vec3};

use super::surface::{MAX_UV_SETS, SurfacePoint, TexPoint, VertexData, surface_footprint, triangle_frame};
use super::{Hit, normalize_robust};
use crate::geom::offset::triangle_point_error;
use crate::geom::{Aabb, Ray};

/// An indexed triangle mesh in world space.
///
/// Triangle `i` is `indices[i]`, counter-clockwise seen from the side its
/// geometric normal `(p1 − p0) × (p2 − p0)` points to.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex indices, three per triangle.
    pub indices: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// A mesh from positions and triangles.
    #[must_use]
    pub fn new(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Self {
        TriangleMesh { positions, indices }
    }

    /// Number of triangles (including degenerate ones).
    #[must_use]
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// True when the mesh has no triangles.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The three vertices of triangle `i`, or `None` when `i` or one of its vertex
    /// indices is out of range.
    #[inline]
    #[must_use]
    pub fn triangle(&self, i: usize) -> Option<[Vec3; 3]> {
        let [a, b, c] = *self.indices.get(i)?;
        Some([*self.positions.get(a as usize)?, *self.positions.get(b as usize)?, *self.positions.get(c as usize)?])
    }

    /// True when triangle `i` can be hit: indices in range, all vertices finite, and
    /// non-zero area. Both backends skip the others, so they never hit them.
    #[must_use]
    pub fn is_valid_triangle(&self, i: usize) -> bool {
        match self.triangle(i) {
            Some([p0, p1, p2]) => {
                p0.is_finite() && p1.is_finite() && p2.is_finite() && (p1 - p0).cross(p2 - p0) != Vec3::ZERO
            }
            None => false,
        }
    }

    /// Bounds of the valid triangles.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        (0..self.len())
            .filter(|&i| self.is_valid_triangle(i))
            .filter_map(|i| self.triangle(i))
            .fold(Aabb::EMPTY, |b, [p0, p1, p2]| b.grow(p0).grow(p1).grow(p2))
    }
}

/// The unit normal of a triangle, `normalize((p1 − p0) × (p2 − p0))`, also for
/// triangles whose cross product's squared length overflows or underflows f32
/// ([`super::normalize_robust`]: edges beyond ~4·10⁹ or below ~10⁻¹⁰).
#[inline]
#[must_use]
pub fn triangle_normal(p0: Vec3, p1: Vec3, p2: Vec3) -> Vec3 {
    normalize_robust((p1 - p0).cross(p2 - p0))
}

impl TriangleMesh {
    /// The surface point of `hit` (on triangle `hit.prim_id`, from `ray`): p from the
    /// barycentrics, its error bound, and the shading normal interpolated from
    /// `normals` (the geometric one without them, or where they cancel out).
    #[must_use]
    pub fn surface_point(&self, ray: &Ray, hit: &Hit, normals: Option<&[Vec3]>) -> SurfacePoint {
        let i = hit.prim_id as usize;
        let (Some(&idx), Some([p0, p1, p2])) = (self.indices.get(i), self.triangle(i)) else {
            return SurfacePoint::on_ray(ray, hit);
        };
        let (b0, b1, b2) = (1.0 - hit.u - hit.v, hit.u, hit.v);
        let p = b0 * p0 + b1 * p1 + b2 * p2;
        let p_error = triangle_point_error([b0, b1, b2], [p0, p1, p2]);
        let ns = normals
            .and_then(|n| {
                let [a, b, c] = idx.map(|k| n.get(k as usize).copied());
                Some((b0 * a? + b1 * b? + b2 * c?).normalize_or_zero())
            })
            .filter(|n| n.is_finite() && *n != Vec3::ZERO)
            .unwrap_or(hit.ng);
        SurfacePoint { p, p_error, ng: hit.ng, ns }
    }

    /// The texture-space data of `hit` at `sp`, for a ray of unit direction `d` whose
    /// cone is `width` wide there: UVs and tangent interpolated from `vertex`, the
    /// frame and footprint of UV set 0.
    #[must_use]
    pub fn tex_point(&self, sp: &SurfacePoint, hit: &Hit, vertex: &VertexData, d: Vec3, width: f32) -> TexPoint {
        let mut q = TexPoint::at(sp.p, sp.ns);
        let width = surface_footprint(width, d, sp.ng);
        let i = hit.prim_id as usize;
        let (Some(&idx), Some(p)) = (self.indices.get(i), self.triangle(i)) else { return q };
        let b = [1.0 - hit.u - hit.v, hit.u, hit.v];
        let corners = |set: &[Vec2]| idx.map(|k| set.get(k as usize).copied().unwrap_or(Vec2::ZERO));
        for (slot, set) in q.uv.iter_mut().zip(vertex.uvs.iter().take(MAX_UV_SETS)) {
            if !set.is_empty() {
                let [a, c, e] = corners(set);
                *slot = b[0] * a + b[1] * c + b[2] * e;
            }
        }
        if let Some(set) = vertex.uvs.first().filter(|s| !s.is_empty())
            && let Some((dpdu, dpdv, scale)) = triangle_frame(p, corners(set))
        {
            (q.dpdu, q.dpdv) = (dpdu, dpdv);
            q.footprint = width * scale;
        }
        q.tangent = vertex.tangents.and_then(|t| {
            let [a, c, e] = idx.map(|k| t.get(k as usize).copied());
            let (a, c, e) = (a?, c?, e?);
            let xyz = (b[0] * a + b[1] * c + b[2] * e).truncate();
            (xyz.is_finite() && xyz != Vec3::ZERO).then(|| xyz.normalize().extend(a.w))
        });
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> TriangleMesh {
        TriangleMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]])
    }

    fn hit(t: f32, u: f32, v: f32, ng: Vec3) -> Hit {
        Hit { t, u, v, ng, geom_id: 0, prim_id: 0 }
    }

    #[test]
    fn triangle_points_come_from_barycentrics() {
        // A ray whose o + t·d is off (as a long ray's would be): the barycentrics win.
        let ray = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
        let sp = triangle().surface_point(&ray, &hit(1.001, 0.25, 0.5, Vec3::Z), None);
        assert_eq!(sp.p, Vec3::new(0.25, 0.5, 0.0));
        assert_eq!(sp.ns, Vec3::Z, "flat without vertex normals");
        // A primitive that does not exist: the point on the ray.
        let missing = Hit { prim_id: 7, ..hit(1.001, 0.25, 0.5, Vec3::Z) };
        assert_eq!(triangle().surface_point(&ray, &missing, None).p, ray.at(1.001));
    }

    #[test]
    fn vertex_normals_are_interpolated() {
        let n = vec![Vec3::Z, Vec3::new(1.0, 0.0, 1.0).normalize(), Vec3::Z];
        let ray = Ray::new(Vec3::new(0.5, 0.0, 1.0), -Vec3::Z);
        let sp = triangle().surface_point(&ray, &hit(1.0, 0.5, 0.0, Vec3::Z), Some(&n));
        assert!((sp.ns - (0.5 * n[0] + 0.5 * n[1]).normalize()).length() < 1e-6);
        // Degenerate interpolation (opposite normals) falls back to n_g.
        let opposite = [Vec3::Z, -Vec3::Z, Vec3::Z];
        assert_eq!(triangle().surface_point(&ray, &hit(1.0, 0.5, 0.0, Vec3::Z), Some(&opposite)).ns, Vec3::Z);
    }

    #[test]
    fn uvs_and_the_frame_follow_the_barycentrics() {
        let uvs = vec![vec![Vec2::ZERO, Vec2::new(0.5, 0.0), Vec2::new(0.0, 0.25)]];
        let vertex = VertexData { uvs: &uvs, ..VertexData::default() };
        let h = hit(1.0, 0.5, 0.5, Vec3::Z);
        let sp = SurfacePoint { p: Vec3::new(0.5, 0.5, 0.0), p_error: Vec3::ZERO, ng: Vec3::Z, ns: Vec3::Z };
        let q = triangle().tex_point(&sp, &h, &vertex, -Vec3::Z, 0.1);
        assert_eq!(q.uv[0], Vec2::new(0.25, 0.125));
        assert_eq!((q.dpdu, q.dpdv), (Vec3::X * 2.0, Vec3::Y * 4.0));
        // √(A_uv/A_world) = √(1/16 / 1/2); seen head on the footprint is not stretched.
        assert!((q.footprint - 0.1 * (0.125f32).sqrt()).abs() < 1e-7, "{}", q.footprint);
    }
}
