//! Shapes: triangle meshes and analytic spheres.

use std::sync::Arc;

use glam::Vec3;

use crate::geom::Aabb;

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
