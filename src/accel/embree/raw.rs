//! Embree's C API in a plain loop, with no [`Accel`](crate::accel::Accel) in between:
//! the baseline `snell bench` measures the wrapper against (`embree-raw`).
//!
//! [`RawScene`] is an [`EmbreeAccel`] built as usual (same device, scene flags, build
//! quality and geometry buffers: the wrapper's own construction), of which only the
//! committed scene is used. [`RawRays`] are the rays as `RTCRay`s, checked once when
//! made (Embree must never see an invalid ray) and with their query's `tfar`, so the
//! timed loops do nothing but copy a ray, call `rtcIntersect1` or `rtcOccluded1` and
//! count: chunks of [`workload::CHUNK`] rays on the current rayon pool, as
//! [`workload::trace`] does.

use rayon::prelude::*;

use super::{EmbreeAccel, sys};
use crate::accel::{AccelInfo, AccelOptions, workload};
use crate::geom::{Ray, Shape, shadow_t_max};
use crate::{Error, Result};

/// A scene built exactly as [`EmbreeAccel::build`] builds it, queried directly.
pub struct RawScene {
    accel: EmbreeAccel,
}

/// Which query a set of [`RawRays`] is for (it sets their `tfar`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    /// Closest hit, `rtcIntersect1`, over `[t_min, t_max]`.
    Intersect,
    /// Occlusion, `rtcOccluded1`, over `[t_min, shadow_t_max(t_max)]` as
    /// [`Accel::occluded`](crate::accel::Accel::occluded) asks.
    Occluded,
}

/// Rays ready for Embree: valid, converted, their range set for one [`Query`].
pub struct RawRays {
    query: Query,
    rays: Vec<sys::RTCRay>,
}

impl RawRays {
    /// `rays` for `query`.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the first ray that is not [`Ray::is_valid`].
    pub fn new(rays: &[Ray], query: Query) -> Result<RawRays> {
        if let Some(i) = rays.iter().position(|r| !r.is_valid()) {
            return Err(Error::Invalid(format!("ray {i} is invalid for Embree: {:?}", rays[i])));
        }
        let t_max = |r: &Ray| match query {
            Query::Intersect => r.t_max,
            Query::Occluded => shadow_t_max(r.t_max),
        };
        let rays = rays.iter().map(|r| super::rtc_ray(r, t_max(r))).collect();
        Ok(RawRays { query, rays })
    }

    /// How many rays.
    #[must_use]
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }
}

impl RawScene {
    /// Builds `shapes` as [`EmbreeAccel::build`] does with `options` (the backend and
    /// packet width are not used).
    ///
    /// # Errors
    /// As [`EmbreeAccel::build`].
    pub fn build(shapes: &[Shape], options: &AccelOptions) -> Result<RawScene> {
        let options = AccelOptions { packet_width: Some(1), ..options.clone() };
        Ok(RawScene { accel: EmbreeAccel::build(shapes, &options)? })
    }

    /// What was built, as the wrapper reports it.
    #[must_use]
    pub fn info(&self) -> AccelInfo {
        crate::accel::Accel::info(&self.accel)
    }

    /// The bytes of Embree's own copies of the vertices and indices, within
    /// [`AccelInfo::memory_bytes`] (see [`EmbreeAccel::geometry_bytes`]).
    #[must_use]
    pub fn geometry_bytes(&self) -> usize {
        self.accel.geometry_bytes()
    }

    /// Traces `rays` on the current rayon pool; returns how many hit (for
    /// [`Query::Intersect`]) or were occluded.
    #[must_use]
    pub fn trace(&self, rays: &RawRays) -> usize {
        let chunks = rays.rays.par_chunks(workload::CHUNK);
        match rays.query {
            Query::Intersect => {
                chunks.map(|chunk| chunk.iter().filter(|r| intersect1(self.accel.scene.raw, r)).count()).sum()
            }
            Query::Occluded => {
                chunks.map(|chunk| chunk.iter().filter(|r| occluded1(self.accel.scene.raw, r)).count()).sum()
            }
        }
    }
}

/// Whether `rtcIntersect1` finds a hit along `ray`.
#[inline]
fn intersect1(scene: sys::RTCScene, ray: &sys::RTCRay) -> bool {
    let mut rayhit = sys::RTCRayHit { ray: *ray, hit: sys::RTCHit::default() };
    rayhit.hit.geomID = sys::RTC_INVALID_GEOMETRY_ID;
    rayhit.hit.instID[0] = sys::RTC_INVALID_GEOMETRY_ID;
    #[cfg(embree3)]
    {
        let mut context = super::intersect_context(false);
        // SAFETY: `scene` is the committed scene of a live `RawScene`; `ray` is valid
        // (checked by `RawRays::new`); `context` and `rayhit` live for the call.
        unsafe { sys::rtcIntersect1(scene, &mut context, &mut rayhit) };
    }
    #[cfg(embree4)]
    {
        let mut args = super::intersect_arguments(false);
        // SAFETY: as above, with `args` for the context.
        unsafe { sys::rtcIntersect1(scene, &mut rayhit, &mut args) };
    }
    rayhit.hit.geomID != sys::RTC_INVALID_GEOMETRY_ID
}

/// Whether `rtcOccluded1` finds anything along `ray`.
#[inline]
fn occluded1(scene: sys::RTCScene, ray: &sys::RTCRay) -> bool {
    let mut r = *ray;
    #[cfg(embree3)]
    {
        let mut context = super::intersect_context(false);
        // SAFETY: `scene` is the committed scene of a live `RawScene`; `ray` is valid
        // (checked by `RawRays::new`); `context` and `r` live for the call.
        unsafe { sys::rtcOccluded1(scene, &mut context, &mut r) };
    }
    #[cfg(embree4)]
    {
        let mut args = sys::RTCOccludedArguments {
            flags: sys::RTC_RAY_QUERY_FLAG_INCOHERENT,
            feature_mask: sys::RTC_FEATURE_FLAG_ALL,
            ..Default::default()
        };
        // SAFETY: as above, with `args` for the context.
        unsafe { sys::rtcOccluded1(scene, &mut r, &mut args) };
    }
    r.tfar == f32::NEG_INFINITY
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::accel::workload::{self, Workload};
    use crate::accel::{Accel, Backend, BuildQuality};
    use crate::geom::shape::generate;

    fn scene() -> (Vec<Shape>, AccelOptions) {
        let shapes = vec![Shape::Triangles(Arc::new(generate::icosphere(Vec3::ZERO, 1.0, 3)))];
        let options = AccelOptions {
            backend: Backend::Embree,
            quality: BuildQuality::Medium,
            robust: false,
            ..Default::default()
        };
        (shapes, options)
    }

    /// The raw loops count what the wrapper answers, ray for ray, on every workload.
    #[test]
    fn raw_loops_count_what_the_wrapper_answers() {
        let (shapes, options) = scene();
        let raw = RawScene::build(&shapes, &options).unwrap();
        let wrapper = EmbreeAccel::build(&shapes, &AccelOptions { packet_width: Some(1), ..options }).unwrap();
        let bounds = shapes[0].bounds();
        let primary = workload::primary_rays(&bounds, 40, 40);
        let points = workload::surface_points(&wrapper, &primary);
        let shadow = workload::shadow_rays(&bounds, &points);
        let incoherent = workload::incoherent_rays(&points, 7);
        for (kind, rays, query) in [
            (Workload::Primary, &primary, Query::Intersect),
            (Workload::Shadow, &shadow, Query::Occluded),
            (Workload::Incoherent, &incoherent, Query::Intersect),
        ] {
            let expected = workload::trace(&wrapper, kind, rays);
            let raw_rays = RawRays::new(rays, query).unwrap();
            assert_eq!(raw_rays.len(), rays.len());
            assert_eq!(raw.trace(&raw_rays), expected, "{kind:?}");
        }
        // Camera rays from the front: some hit, some miss; shadow rays from the lit
        // side reach the light, from the far side they are blocked by the sphere.
        let hits = workload::trace(&wrapper, Workload::Primary, &primary);
        assert!(hits > 0 && hits < primary.len(), "{hits} of {}", primary.len());
        let blocked = workload::trace(&wrapper, Workload::Shadow, &shadow);
        assert!(blocked > 0 && blocked < shadow.len(), "{blocked} of {}", shadow.len());
        assert_eq!(raw.info().memory_bytes, wrapper.info().memory_bytes);
        assert_eq!(raw.geometry_bytes(), wrapper.geometry_bytes());
    }

    #[test]
    fn invalid_rays_are_refused_by_index() {
        let good = Ray::new(Vec3::ZERO, Vec3::X);
        let bad = Ray::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::X);
        let e = RawRays::new(&[good, good, bad], Query::Intersect).err().unwrap().to_string();
        assert!(e.contains("ray 2 is invalid for Embree"), "{e}");
        assert!(RawRays::new(&[], Query::Occluded).unwrap().is_empty());
    }
}
