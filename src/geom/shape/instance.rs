//! Instances: a shape placed by an affine transform, and hits on it brought to world
//! space.

use glam::{Affine3A, Mat3A, Vec3};

use super::surface::{SurfacePoint, TexPoint, VertexData};
use super::{Hit, Shape};
use crate::geom::float::gamma;
use crate::geom::{Aabb, Ray};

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

impl Instance {
    /// `hit` on this instance as a hit on its prototype, in object space.
    #[inline]
    #[must_use]
    pub fn object_hit(&self, hit: &Hit) -> Hit {
        Hit { geom_id: self.shape, ng: self.normal_to_object(hit.ng), ..*hit }
    }

    /// The surface point of `hit` on this instance of `shape` (with `vertex` data):
    /// the prototype's in object space, then placed, with its error bound
    /// ([`Instance::point_to_world`]).
    #[must_use]
    pub fn surface_point(&self, ray: &Ray, hit: &Hit, shape: &Shape, vertex: &VertexData) -> SurfacePoint {
        let sp = shape.surface_point(&self.ray_to_object(ray), &self.object_hit(hit), vertex);
        let (p, p_error) = self.point_to_world(sp.p, sp.p_error);
        SurfacePoint { p, p_error, ng: hit.ng, ns: self.normal_to_world(sp.ns) }
    }

    /// The texture-space data of `hit` at the world-space `sp` on this instance of
    /// `shape`: the prototype's in object space (3D textures follow the instance), the
    /// frame and normal then placed in world space.
    #[must_use]
    pub fn tex_point(
        &self,
        sp: &SurfacePoint,
        hit: &Hit,
        shape: &Shape,
        vertex: &VertexData,
        (d, width): (Vec3, f32),
    ) -> TexPoint {
        let local = self.object_hit(hit);
        let object = SurfacePoint {
            p: self.to_object.transform_point3(sp.p),
            p_error: Vec3::ZERO,
            ng: local.ng,
            ns: self.normal_to_object(sp.ns),
        };
        let d_object = self.to_object.transform_vector3(d);
        let stretch = d_object.length();
        let mut q = shape.tex_point(&object, &local, vertex, d_object / stretch, width * stretch);
        (q.dpdu, q.dpdv) = (self.to_world.transform_vector3(q.dpdu), self.to_world.transform_vector3(q.dpdv));
        q.n = sp.ns;
        q.tangent = q.tangent.and_then(|t| {
            let xyz = self.to_world.transform_vector3(t.truncate()).normalize_or_zero();
            // A mirroring placement flips the bitangent's handedness.
            let w = if self.mirrors() { -t.w } else { t.w };
            (xyz != Vec3::ZERO).then(|| xyz.extend(w))
        });
        q
    }
}
