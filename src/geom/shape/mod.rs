//! Shapes: triangle meshes, analytic spheres and instances of them, and the hits rays make
//! on them.

#[cfg(any(test, feature = "testing"))]
pub mod generate;

use std::sync::Arc;

use glam::{Affine3A, Mat3A, Vec3};

use super::float::gamma;
use super::{Aabb, Ray};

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

    /// The three vertices of triangle `i`, or `None` when an index is out of range.
    #[inline]
    #[must_use]
    pub fn triangle(&self, i: usize) -> Option<[Vec3; 3]> {
        let [a, b, c] = self.indices[i];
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
}

/// One shape of a scene's shape list placed in the world by an affine
/// transform: the same triangles drawn several times without being copied.
///
/// The shape it points to is a *prototype*: its positions, normals and tangents are in
/// object space, and it is drawn only through its instances. Built by [`Instance::new`],
/// which keeps only invertible, finite transforms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    shape: u32,
    to_world: Affine3A,
    to_object: Affine3A,
    /// Inverse transpose of the linear part: object-space normals to world space.
    normal_to_world: Mat3A,
}

impl Instance {
    /// Shape `shape` placed by `to_world`, or `None` when the transform is not finite or
    /// not invertible (zero, NaN or infinite determinant, or an inverse that overflows).
    #[must_use]
    pub fn new(shape: u32, to_world: Affine3A) -> Option<Instance> {
        let det = to_world.matrix3.determinant();
        if !to_world.is_finite() || det == 0.0 || !det.is_finite() {
            return None;
        }
        let to_object = to_world.inverse();
        let normal_to_world = to_world.matrix3.inverse().transpose();
        (to_object.is_finite() && normal_to_world.is_finite()).then_some(Instance {
            shape,
            to_world,
            to_object,
            normal_to_world,
        })
    }

    /// Index of the placed shape in the scene's shape list.
    #[inline]
    #[must_use]
    pub fn shape(&self) -> u32 {
        self.shape
    }

    /// Object space to world space.
    #[inline]
    #[must_use]
    pub fn to_world(&self) -> Affine3A {
        self.to_world
    }

    /// World space to object space.
    #[inline]
    #[must_use]
    pub fn to_object(&self) -> Affine3A {
        self.to_object
    }

    /// True when the transform mirrors (negative determinant).
    #[must_use]
    pub fn mirrors(&self) -> bool {
        self.to_world.matrix3.determinant() < 0.0
    }

    /// `ray` in object space. The direction is transformed, not renormalized, so a
    /// hit's `t` is the same in both spaces.
    #[inline]
    #[must_use]
    pub fn ray_to_object(&self, ray: &Ray) -> Ray {
        let m = &self.to_object;
        Ray::with_range(m.transform_point3(ray.o), m.transform_vector3(ray.d), ray.t_min, ray.t_max)
    }

    /// A unit object-space normal in world space (by the inverse transpose).
    #[inline]
    #[must_use]
    pub fn normal_to_world(&self, n: Vec3) -> Vec3 {
        (self.normal_to_world * n).normalize_or_zero()
    }

    /// A unit world-space normal in object space (by the transpose of the linear part).
    #[inline]
    #[must_use]
    pub fn normal_to_object(&self, n: Vec3) -> Vec3 {
        (self.to_world.matrix3.transpose() * n).normalize_or_zero()
    }

    /// An object-space point `p` with per-coordinate error bound `error` in world space,
    /// with the error bound of the result: pbrt-v4's `Transform::operator()(Point3fi)`,
    /// δ′ = (γ₃ + 1)·|M|·δ + γ₃·(|M|·|p| + |t|) per row, with |M| the element-wise
    /// absolute linear part and t the translation.
    #[inline]
    #[must_use]
    pub fn point_to_world(&self, p: Vec3, error: Vec3) -> (Vec3, Vec3) {
        let m = self.to_world.matrix3;
        let abs = Mat3A::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let g3 = gamma(3);
        let error = (g3 + 1.0) * (abs * error) + g3 * (abs * p.abs() + Vec3::from(self.to_world.translation.abs()));
        (self.to_world.transform_point3(p), error)
    }

    /// The instance's world-space bounds: the box around the eight transformed corners
    /// of the shape's object-space `bounds`.
    #[must_use]
    pub fn world_bounds(&self, bounds: Aabb) -> Aabb {
        if bounds.is_empty() {
            return Aabb::EMPTY;
        }
        (0..8).fold(Aabb::EMPTY, |b, i| {
            let corner = Vec3::new(
                if i & 1 == 0 { bounds.min.x } else { bounds.max.x },
                if i & 2 == 0 { bounds.min.y } else { bounds.max.y },
                if i & 4 == 0 { bounds.min.z } else { bounds.max.z },
            );
            b.grow(self.to_world.transform_point3(corner))
        })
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

/// The unit normal of a triangle, `normalize((p1 − p0) × (p2 − p0))`, also for
/// triangles whose cross product's squared length overflows or underflows f32
/// ([`super::normalize_robust`]: edges beyond ~4·10⁹ or below ~10⁻¹⁰).
#[inline]
#[must_use]
pub fn triangle_normal(p0: Vec3, p1: Vec3, p2: Vec3) -> Vec3 {
    super::normalize_robust((p1 - p0).cross(p2 - p0))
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
