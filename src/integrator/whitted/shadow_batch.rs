//! The shadow rays of one shading point toward one light, answered together.
//!
//! An area light's N samples (and the environment's, and the emitting meshes') leave one
//! point toward one light: coherent rays, which Embree answers as packets
//! (`rtcOccluded4/8/16`) faster than one by one, and our BVH walks together
//! ([`Accel::occluded_batch`]). The batch keeps each sample's reflected radiance
//! f_r·E⊥·cosθ and its ray, and on [`ShadowBatch::flush`] adds the unblocked ones to
//! the running sum in the order they came: the sum is the same bits as one ray at a
//! time, since the backends answer a batch exactly as they answer single rays.

use glam::Vec3;

use crate::accel::Accel;
use crate::geom::Ray;
use crate::integrator::stats::RenderStats;
use crate::shading::radiance::Radiance;

/// Most shadow rays answered at once: two of Embree's 8-wide packets.
pub(super) const BATCH: usize = 16;

/// Samples waiting for their shadow rays, and the sum they go to.
pub(super) struct ShadowBatch<R> {
    /// The running sum (everything before the batch, then the batch's unblocked terms).
    sum: R,
    terms: [R; BATCH],
    /// Per term, the index of its ray in `rays` (`None`: nothing to test, it counts).
    ray_of: [Option<u8>; BATCH],
    rays: [Ray; BATCH],
    len: usize,
    traced: usize,
}

impl<R: Radiance> ShadowBatch<R> {
    /// An empty batch adding to `sum`.
    #[inline]
    pub(super) fn new(sum: R) -> Self {
        let filler = Ray::new(Vec3::ZERO, Vec3::Z);
        ShadowBatch { sum, terms: [sum; BATCH], ray_of: [None; BATCH], rays: [filler; BATCH], len: 0, traced: 0 }
    }

    /// Adds `term` behind the shadow ray `ray` (`None`: unshadowed), answering the batch
    /// when it is full.
    #[inline]
    pub(super) fn push(&mut self, term: R, ray: Option<Ray>, accel: &dyn Accel, stats: &mut RenderStats) {
        self.terms[self.len] = term;
        self.ray_of[self.len] = ray.map(|r| {
            self.rays[self.traced] = r;
            self.traced += 1;
            (self.traced - 1) as u8
        });
        self.len += 1;
        if self.len == BATCH {
            self.flush(accel, stats);
        }
    }

    /// Traces the waiting rays and adds the terms that are not blocked, in order.
    pub(super) fn flush(&mut self, accel: &dyn Accel, stats: &mut RenderStats) {
        let mut blocked = [false; BATCH];
        match self.traced {
            0 => {}
            1 => blocked[0] = accel.occluded(&self.rays[0]),
            n => {
                accel.occluded_batch(&self.rays[..n], &mut blocked[..n]);
                stats.batched_shadow_rays += n as u64;
            }
        }
        stats.shadow_rays += self.traced as u64;
        for (term, ray) in self.terms[..self.len].iter().zip(&self.ray_of[..self.len]) {
            if ray.is_none_or(|k| !blocked[usize::from(k)]) {
                self.sum += *term;
            }
        }
        (self.len, self.traced) = (0, 0);
    }

    /// The sum, once the waiting rays are answered.
    #[inline]
    pub(super) fn finish(mut self, accel: &dyn Accel, stats: &mut RenderStats) -> R {
        self.flush(accel, stats);
        self.sum
    }
}
