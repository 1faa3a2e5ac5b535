//! Ray queries: one trait, two backends.
//!
//! [`Accel`] answers closest-hit and occlusion queries over a scene's shapes.
//! Intel Embree (feature `embree`) and our own BVH ([`bvh`]) implement it and
//! must give the same answers: the agreement tests in `tests/` compare them.

pub mod bvh;
#[cfg(feature = "embree")]
#[allow(unsafe_code)]
pub mod embree;
pub mod object_range;
#[cfg(any(test, feature = "testing"))]
pub mod workload;

use std::fmt;

pub use crate::geom::Hit;
use crate::geom::{Instance, Ray, Shape};
use crate::{Error, Result};

/// Closest-hit and occlusion queries over a fixed set of shapes.
///
/// Both queries consider hits with `t_min ≤ t ≤ t_max` (a hit exactly at an end
/// is not promised either way) and cull no faces: refracted rays leave through
/// back faces. Invalid rays (see [`Ray::is_valid`]) miss, and so, in a scene with
/// instances, do rays some instance could carry beyond Embree's range in its own
/// space ([`object_range::ObjectRange`]).
pub trait Accel: Send + Sync {
    /// The closest hit along `ray`, if any.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;

    /// True when anything lies along `ray` within its range (any hit, not the closest).
    fn occluded(&self, ray: &Ray) -> bool;

    /// [`Accel::intersect`] for many rays; coherent rays (camera rays of a tile) may be faster here.
    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        for (ray, hit) in rays.iter().zip(hits) {
            *hit = self.intersect(ray);
        }
    }

    /// [`Accel::intersect`] for each of many rays on its own, with its hits to the bit
    /// (not packets, which may round otherwise), each written straight into its slot:
    /// the caller reads them later, not from a returned value it copies at once.
    fn intersect_each(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        for (ray, hit) in rays.iter().zip(hits) {
            *hit = self.intersect(ray);
        }
    }

    /// [`Accel::occluded`] for many rays.
    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool]) {
        assert_eq!(rays.len(), occluded.len(), "one answer slot per ray");
        for (ray, out) in rays.iter().zip(occluded) {
            *out = self.occluded(ray);
        }
    }

    /// The fewest rays for which [`Accel::occluded_batch`] is faster than as many
    /// [`Accel::occluded`] calls (`usize::MAX`: never, the default), so that callers
    /// batch only where it pays.
    fn occlusion_batch_size(&self) -> usize {
        usize::MAX
    }

    /// What was built, and what it costs.
    fn info(&self) -> AccelInfo;
}

/// A description of a built accelerator.
#[derive(Clone, Debug, PartialEq)]
pub struct AccelInfo {
    /// Backend name, e.g. "bvh" or "embree".
    pub backend: Backend,
    /// Primitives the structure holds (valid triangles and spheres).
    pub primitives: usize,
    /// Bytes of memory held by the structure (including its own copies of the primitives).
    pub memory_bytes: usize,
    /// Wall-clock build time in seconds.
    pub build_seconds: f64,
}

/// The intersection backends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Intel Embree, through FFI.
    Embree,
    /// snell's own bounding volume hierarchy.
    Bvh,
}

impl Backend {
    /// Backends compiled into this build.
    #[must_use]
    pub fn available() -> &'static [Backend] {
        if cfg!(feature = "embree") { &[Backend::Embree, Backend::Bvh] } else { &[Backend::Bvh] }
    }

    /// The default backend: Embree when built in, else the BVH.
    #[must_use]
    pub fn default_for_build() -> Backend {
        Self::available()[0]
    }

    /// The backend's name as the CLI and scene files spell it (read back by its
    /// `FromStr`, in [`crate::scene::settings`]).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Backend::Embree => "embree",
            Backend::Bvh => "bvh",
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Build quality: Embree's, and for our BVH whether it makes spatial splits (only at
/// `High`, as Embree does; `Low` builds the same tree as `Medium`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BuildQuality {
    /// Fastest build, slowest traversal (Morton).
    Low,
    /// Binned SAH: Embree's default.
    #[default]
    Medium,
    /// Spatial splits: slowest build, fastest traversal.
    High,
}

impl BuildQuality {
    /// The quality's name in scene files and on the command line (read back by its
    /// `FromStr`, in [`crate::scene::settings`]).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            BuildQuality::Low => "low",
            BuildQuality::Medium => "medium",
            BuildQuality::High => "high",
        }
    }
}

impl fmt::Display for BuildQuality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How to build an accelerator.
#[derive(Clone, Debug, PartialEq)]
pub struct AccelOptions {
    /// Which backend.
    pub backend: Backend,
    /// Build quality (Embree's; `High` also gives our BVH spatial splits).
    pub quality: BuildQuality,
    /// Embree's `RTC_SCENE_FLAG_ROBUST`: slower, but no hits lost on edges and vertices.
    pub robust: bool,
    /// Packets in [`Accel::intersect_batch`]. Embree's packet width for it and for
    /// [`Accel::occluded_batch`]: 1 (single rays), 4, 8 or 16; `None` takes the widest
    /// the library runs natively. Our BVH: `Some(w)` with w > 1 traces its packets of
    /// closest hits ([`bvh::Bvh::set_packets`]; its occlusion batches and the
    /// instanced [`bvh::TwoLevel`] stay as they are), `None` and `Some(1)` single rays,
    /// which are as fast.
    pub packet_width: Option<usize>,
    /// Our BVH's build parameters.
    pub bvh: bvh::BvhOptions,
}

impl AccelOptions {
    /// The parameters our BVH is built with: [`Self::bvh`], with spatial splits
    /// ([`bvh::SpatialSplits::ON`]) at [`BuildQuality::High`] unless it sets its own.
    #[must_use]
    pub fn bvh_options(&self) -> bvh::BvhOptions {
        let spatial = if self.quality == BuildQuality::High && !self.bvh.spatial.enabled() {
            bvh::SpatialSplits::ON
        } else {
            self.bvh.spatial
        };
        bvh::BvhOptions { spatial, ..self.bvh.clone() }
    }
}

impl Default for AccelOptions {
    fn default() -> Self {
        AccelOptions {
            backend: Backend::default_for_build(),
            quality: BuildQuality::Medium,
            robust: true,
            packet_width: None,
            bvh: bvh::BvhOptions::default(),
        }
    }
}

/// Builds the chosen backend over `shapes`.
///
/// # Errors
/// [`Error::BackendUnavailable`] when Embree is asked for in a build without it;
/// [`Error::Embree`] when Embree fails.
pub fn build(shapes: &[Shape], options: &AccelOptions) -> Result<Box<dyn Accel>> {
    build_instanced(shapes, &[], options)
}

/// Builds the chosen backend over `shapes` and `instances` (a scene's
/// [`crate::scene::Scene::shapes`] and [`crate::scene::Scene::instances`]): shapes
/// some instance points to are drawn only through their instances, each stored once.
/// Without instances this is [`build`]'s single-level structure.
///
/// Embree: one child scene per prototype, instanced by `RTC_GEOMETRY_TYPE_INSTANCE`
/// geometries. BVH: [`bvh::TwoLevel`], a top-level tree over the instances'
/// world bounds above one shared [`bvh::Bvh`] per prototype.
///
/// # Errors
/// As [`build`].
pub fn build_instanced(shapes: &[Shape], instances: &[Instance], options: &AccelOptions) -> Result<Box<dyn Accel>> {
    match options.backend {
        Backend::Bvh if instances.is_empty() => {
            let mut bvh = bvh::Bvh::build(shapes, &options.bvh_options());
            bvh.set_packets(options.packet_width.is_some_and(|w| w > 1));
            Ok(Box::new(bvh))
        }
        Backend::Bvh => Ok(Box::new(bvh::TwoLevel::build(shapes, instances, &options.bvh_options()))),
        #[cfg(feature = "embree")]
        Backend::Embree => Ok(Box::new(embree::EmbreeAccel::build_instanced(shapes, instances, options)?)),
        #[cfg(not(feature = "embree"))]
        Backend::Embree => Err(Error::BackendUnavailable("embree".into())),
    }
}

/// A rayon pool of `threads` threads (0: one per core) for tracing rays. Each thread
/// sets flush-to-zero/denormals-are-zero first, as Embree asks of its callers; the BVH
/// runs on the same threads, so both backends see the same float environment.
///
/// # Errors
/// [`Error::Invalid`] when the pool cannot be created.
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| {
            #[cfg(feature = "embree")]
            embree::set_flush_denormals();
        })
        .build()
        .map_err(|e| Error::Invalid(format!("cannot start {threads} render threads: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn high_quality_gives_the_bvh_spatial_splits() {
        let at = |quality| AccelOptions { quality, ..AccelOptions::default() }.bvh_options().spatial;
        assert_eq!(at(BuildQuality::High), bvh::SpatialSplits::ON);
        assert_eq!(at(BuildQuality::Medium), bvh::SpatialSplits::OFF);
        assert_eq!(at(BuildQuality::Low), bvh::SpatialSplits::OFF);
        // Settings of its own win.
        let own = bvh::SpatialSplits { alpha: 1e-3, duplication: 0.1, bins: 8 };
        let bvh = bvh::BvhOptions { spatial: own, ..bvh::BvhOptions::default() };
        let options = AccelOptions { quality: BuildQuality::High, bvh, ..AccelOptions::default() };
        assert_eq!(options.bvh_options().spatial, own);
    }
}
