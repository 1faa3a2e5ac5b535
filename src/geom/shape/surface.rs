//! Where a ray hit, ready to shade: the accurate point with its error bound and the
//! normals ([`SurfacePoint`]), and for textured materials its texture-space data
//! ([`TexPoint`]). Each shape computes its own ([`super::TriangleMesh`],
//! [`super::Sphere`], [`super::Instance`]); [`super::Shape`] picks the right one.
//!
//! The position is recomputed from the primitive rather than taken as o + t·d, whose
//! error grows with the ray's length: from the barycentrics for triangles,
//! p = (1 − u − v)·p₀ + u·p₁ + v·p₂, and reprojected onto the sphere for spheres,
//! p = c + r·n with n = (o + t·d − c)/|o + t·d − c|. The robust offset of
//! [`crate::geom::offset`] relies on this accuracy.
//!
//! Shading normals: the vertex normals interpolated with the same barycentrics,
//! n_s = normalize((1 − u − v)·n₀ + u·n₁ + v·n₂), when the mesh has them; the geometric
//! normal otherwise; (p − c)/r on spheres.
//!
//! Texture coordinates are only computed for hits on textured materials: the UVs
//! interpolated with the barycentrics, ∂p/∂u and ∂p/∂v of the triangle's UV set 0 (a
//! fallback frame about n_s for zero-area UV triangles), the interpolated tangent, and
//! the footprint. Spheres get u = φ/2π, v = θ/π, with θ from +y (the top of the image
//! at the north pole) and φ = atan2(−z, x).

use glam::{Vec2, Vec3, Vec4};

use super::Hit;
use crate::geom::Ray;
use crate::geom::float::gamma;

/// UV sets a hit carries (glTF TEXCOORD_0 to TEXCOORD_3).
pub const MAX_UV_SETS: usize = 4;

/// Where a ray hit, ready to shade.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Position on the surface.
    pub p: Vec3,
    /// Bound on the rounding error of `p`, per coordinate ([`crate::geom::offset`]).
    pub p_error: Vec3,
    /// Unit geometric normal as the hit reports it (not oriented to the ray).
    pub ng: Vec3,
    /// Unit shading normal (any orientation; it is oriented when shading).
    pub ns: Vec3,
}

impl SurfacePoint {
    /// The point o + t·d of `hit` on `ray`, with pbrt's bound for a point from the
    /// ray, γ₇·(|o| + |t·d|), and the geometric normal for shading: what a hit is when
    /// its primitive cannot be found.
    #[must_use]
    pub fn on_ray(ray: &Ray, hit: &Hit) -> Self {
        let p = ray.at(hit.t);
        let p_error = gamma(7) * (ray.o.abs() + (hit.t * ray.d).abs());
        SurfacePoint { p, p_error, ng: hit.ng, ns: hit.ng }
    }
}

/// The per-vertex shading data of a mesh, indexed like its positions (`None` or empty
/// where the mesh has none).
#[derive(Clone, Copy, Debug, Default)]
pub struct VertexData<'a> {
    /// Unit shading normals.
    pub normals: Option<&'a [Vec3]>,
    /// Texture coordinates, one array per UV set.
    pub uvs: &'a [Vec<Vec2>],
    /// Tangents, xyz unit and w = ±1 the bitangent sign.
    pub tangents: Option<&'a [Vec4]>,
}

/// The texture-space data of a hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexPoint {
    /// Position (3D procedurals).
    pub p: Vec3,
    /// Texture coordinates per UV set (zero for sets the surface lacks).
    pub uv: [Vec2; MAX_UV_SETS],
    /// ∂p/∂u and ∂p/∂v of UV set 0 (an orthogonal fallback frame when the UVs are
    /// missing or degenerate: never NaN).
    pub dpdu: Vec3,
    /// See `dpdu`.
    pub dpdv: Vec3,
    /// The unperturbed unit shading normal.
    pub n: Vec3,
    /// The interpolated tangent (xyz, w = bitangent sign), when the surface has them.
    pub tangent: Option<Vec4>,
    /// Width of the ray's footprint in UV units (0: a point).
    pub footprint: f32,
}

impl TexPoint {
    /// A point with no UVs, an arbitrary frame about `n` and no footprint (3D textures).
    #[must_use]
    pub fn at(p: Vec3, n: Vec3) -> Self {
        let (dpdu, dpdv) = fallback_frame(n);
        TexPoint { p, uv: [Vec2::ZERO; MAX_UV_SETS], dpdu, dpdv, n, tangent: None, footprint: 0.0 }
    }
}

/// The footprint width `width` of a ray of unit direction `d` at a surface of normal
/// `ng`: it stretches by 1/|cos θ| on oblique surfaces (bounded at grazing angles).
#[inline]
#[must_use]
pub fn surface_footprint(width: f32, d: Vec3, ng: Vec3) -> f32 {
    width / d.dot(ng).abs().max(0.01)
}

/// Two vectors completing unit `n` to a right-handed orthonormal frame (u × v = n).
#[must_use]
pub fn fallback_frame(n: Vec3) -> (Vec3, Vec3) {
    let n = if n.is_finite() && n != Vec3::ZERO { n.normalize() } else { Vec3::Z };
    n.any_orthonormal_pair()
}

/// ∂p/∂u, ∂p/∂v of a triangle with positions `p` and texture coordinates `uv`, and
/// √(A_uv/A_world) (UV units per scene unit); `None` when the UV triangle (or the
/// triangle) has no area, or the result is not finite.
#[must_use]
pub fn triangle_frame(p: [Vec3; 3], uv: [Vec2; 3]) -> Option<(Vec3, Vec3, f32)> {
    let (d02, d12) = (uv[0] - uv[2], uv[1] - uv[2]);
    let (p02, p12) = (p[0] - p[2], p[1] - p[2]);
    let det = d02.x * d12.y - d02.y * d12.x;
    let area = p02.cross(p12).length();
    if det.abs() < 1e-12 || area == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let dpdu = (d12.y * p02 - d02.y * p12) * inv;
    let dpdv = (d02.x * p12 - d12.x * p02) * inv;
    let scale = (det.abs() / area).sqrt();
    (dpdu.is_finite() && dpdv.is_finite() && scale.is_finite() && dpdu.cross(dpdv) != Vec3::ZERO)
        .then_some((dpdu, dpdv, scale))
}
