//! snell's own BVH (placeholder while it is written).
use crate::accel::{Accel, AccelInfo, Backend, Hit};
use crate::geom::Ray;
use crate::scene::Shape;

/// Build parameters of the BVH.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhOptions {}

/// The BVH.
pub struct Bvh {}

impl Bvh {
    /// Builds over `shapes`.
    pub fn build(_shapes: &[Shape], _options: &BvhOptions) -> Self {
        Bvh {}
    }
}

impl Accel for Bvh {
    fn intersect(&self, _ray: &Ray) -> Option<Hit> {
        None
    }
    fn occluded(&self, _ray: &Ray) -> bool {
        false
    }
    fn info(&self) -> AccelInfo {
        AccelInfo { backend: Backend::Bvh, primitives: 0, memory_bytes: 0, build_seconds: 0.0 }
    }
}
