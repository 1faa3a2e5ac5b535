//! Shapes: triangle meshes, analytic spheres and instances of them, and the hits rays make
//! on them.

#[cfg(any(test, feature = "testing"))]
pub mod generate;
mod instance;
mod sphere;
pub mod surface;
mod triangle;

use std::sync::Arc;

use glam::Vec3;

pub use instance::Instance;
pub use sphere::Sphere;
pub use surface::{MAX_UV_SETS, SurfacePoint, TexPoint, VertexData};
pub use triangle::{TriangleMesh, triangle_normal};

use super::{Aabb, Ray, normalize_robust};

/// One geometry of a scene. Its index in the scene's shape list is the
/// geometry id that hits report; the primitive id is the triangle or sphere index.
#[derive(Clone, Debug)]
pub enum Shape {
    /// A triangle mesh.
    Triangles(Arc<TriangleMesh>),
    /// A set of spheres.
    Spheres(Arc<Vec<Sphere>>),
}

impl Shape {
    /// Number of primitives (triangles or spheres), including invalid ones.
    #[must_use]
    pub fn len(&self) -> usize {
        match self {
            Shape::Triangles(m) => m.len(),
            Shape::Spheres(s) => s.len(),
        }
    }

    /// True when the shape has no primitives.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bounds of the valid primitives.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Triangles(m) => m.bounds(),
            Shape::Spheres(s) => s.iter().filter(|s| s.is_valid()).fold(Aabb::EMPTY, |b, s| b.union(s.bounds())),
        }
    }

    /// The surface point of `hit` (a hit on this shape, in its own space) from `ray`,
    /// with the mesh's `vertex` data.
    #[must_use]
    pub fn surface_point(&self, ray: &Ray, hit: &Hit, vertex: &VertexData) -> SurfacePoint {
        match self {
            Shape::Triangles(mesh) => mesh.surface_point(ray, hit, vertex.normals),
            Shape::Spheres(spheres) => match spheres.get(hit.prim_id as usize) {
                Some(s) => s.surface_point(ray, hit),
                None => SurfacePoint::on_ray(ray, hit),
            },
        }
    }

    /// The texture-space data of `hit` at `sp` for a ray of unit direction `d` whose
    /// cone is `width` wide there.
    #[must_use]
    pub fn tex_point(&self, sp: &SurfacePoint, hit: &Hit, vertex: &VertexData, d: Vec3, width: f32) -> TexPoint {
        match self {
            Shape::Triangles(mesh) => mesh.tex_point(sp, hit, vertex, d, width),
            Shape::Spheres(spheres) => match spheres.get(hit.prim_id as usize) {
                Some(s) => s.tex_point(sp, d, width),
                None => TexPoint::at(sp.p, sp.ns),
            },
        }
    }
}

/// A ray's closest intersection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit, in units of the ray's direction.
    pub t: f32,
    /// Barycentric coordinate of vertex 1: the hit is `(1 − u − v)·p0 + u·p1 + v·p2`.
    /// Zero for spheres.
    pub u: f32,
    /// Barycentric coordinate of vertex 2. Zero for spheres.
    pub v: f32,
    /// Unit geometric normal in world space: `normalize((p1 − p0) × (p2 − p0))` for
    /// triangles, outward for spheres; on an instance, the object-space normal by the
    /// inverse transpose of its transform.
    pub ng: Vec3,
    /// Geometry id: the index of the shape in the shape list, or for a hit on
    /// instance k, `shapes.len() + k` (see `Scene` in the `scene` module).
    pub geom_id: u32,
    /// Index of the triangle or sphere within its shape (the prototype's, on an instance).
    pub prim_id: u32,
}

/// Per shape of `count`, whether some instance points to it (a prototype, drawn only
/// through its instances).
#[must_use]
pub fn prototype_mask(count: usize, instances: &[Instance]) -> Vec<bool> {
    let mut mask = vec![false; count];
    for i in instances {
        if let Some(m) = mask.get_mut(i.shape() as usize) {
            *m = true;
        }
    }
    mask
}
