//! `snell bench`'s `embree-raw` configurations: Embree's C API called in a plain loop
//! (`snell::accel::embree::raw`) on a scene built as `embree-medium` builds it, so
//! that the wrapper's cost per ray is a figure of every run (the `vs raw` columns:
//! each single-ray Embree configuration at medium quality over its raw loop, same
//! robust flag, workload and threads).
//!
//! `embree-raw` is medium quality without `RTC_SCENE_FLAG_ROBUST`, `embree-raw-robust`
//! with it, each measured when the run has medium quality and that robust setting.
//! Workloads: those whose wrapper calls are one `intersect` or `occluded` per ray
//! (primary, shadow, incoherent, secondary); the raw rays are held as `RTCRay`s, so
//! the area-shadow ones (16 per camera hit) are left out to keep memory down.

#[cfg(feature = "embree")]
use snell::accel::workload::Workload;
use snell::accel::{self, Accel, AccelOptions, Backend, BuildQuality};
use snell::geom::{Ray, Shape};

use crate::bench::{Kind, Record};

#[cfg(feature = "embree")]
pub use snell::accel::embree::raw::{Query, RawRays, RawScene};

/// Without Embree there is no raw scene.
#[cfg(not(feature = "embree"))]
pub enum RawScene {}

/// What a configuration traces through: the `Accel` trait, or Embree's raw loop.
pub enum Structure {
    Wrapped(Box<dyn Accel>),
    Raw(RawScene),
}

impl Structure {
    /// Builds configuration `name` over `shapes`; returns the structure, its build time
    /// and the bytes it holds. A raw scene's memory note is printed when `note`.
    pub fn build(
        name: &str,
        shapes: &[Shape],
        options: &AccelOptions,
        note: bool,
    ) -> snell::Result<(Self, f64, usize)> {
        if !is_raw(name) {
            let a = accel::build(shapes, options)?;
            let info = a.info();
            return Ok((Structure::Wrapped(a), info.build_seconds, info.memory_bytes));
        }
        let (scene, seconds, memory, geometry) = build(shapes, options)?;
        if note {
            let triangles = shapes.iter().map(|s| if let Shape::Triangles(m) = s { m.len() } else { 0 }).sum();
            eprintln!("{}", memory_note(name, memory, geometry, triangles));
        }
        Ok((Structure::Raw(scene), seconds, memory))
    }
}

/// The name of the raw configuration for `robust`.
fn name(robust: bool) -> &'static str {
    if robust { "embree-raw-robust" } else { "embree-raw" }
}

/// Whether the configuration named `backend` is a raw loop.
pub fn is_raw(backend: &str) -> bool {
    backend.starts_with("embree-raw")
}

/// The raw loop a configuration is compared with: the single-ray wrapper at medium
/// quality, and the raw loops themselves (ratio 1).
fn baseline(backend: &str) -> Option<&'static str> {
    match backend {
        "embree-medium" | "embree-raw" => Some(name(false)),
        "embree-medium-robust" | "embree-raw-robust" => Some(name(true)),
        _ => None,
    }
}

/// The raw configurations of a run measuring `qualities` and `robust` (none without Embree).
pub fn configs(qualities: &[BuildQuality], robust: &[bool]) -> Vec<(String, AccelOptions)> {
    if !Backend::available().contains(&Backend::Embree) || !qualities.contains(&BuildQuality::Medium) {
        return Vec::new();
    }
    let options = |robust| AccelOptions {
        backend: Backend::Embree,
        quality: BuildQuality::Medium,
        robust,
        packet_width: Some(1),
        ..Default::default()
    };
    robust.iter().map(|&rb| (name(rb).to_string(), options(rb))).collect()
}

/// Whether a raw loop measures `kind`.
pub fn measures(kind: Kind) -> bool {
    matches!(kind, Kind::Base(_) | Kind::Secondary)
}

/// The workloads' rays, converted for the raw loops.
#[cfg(feature = "embree")]
pub struct RawSet {
    primary: RawRays,
    shadow: RawRays,
    incoherent: RawRays,
    secondary: RawRays,
}

/// Without Embree, nothing.
#[cfg(not(feature = "embree"))]
pub struct RawSet;

impl RawSet {
    /// The rays of each workload a raw loop [`measures`].
    #[cfg(feature = "embree")]
    pub fn new(primary: &[Ray], shadow: &[Ray], incoherent: &[Ray], secondary: &[Ray]) -> snell::Result<RawSet> {
        Ok(RawSet {
            primary: RawRays::new(primary, Query::Intersect)?,
            shadow: RawRays::new(shadow, Query::Occluded)?,
            incoherent: RawRays::new(incoherent, Query::Intersect)?,
            secondary: RawRays::new(secondary, Query::Intersect)?,
        })
    }

    /// Without Embree, nothing.
    #[cfg(not(feature = "embree"))]
    pub fn new(_: &[Ray], _: &[Ray], _: &[Ray], _: &[Ray]) -> snell::Result<RawSet> {
        Ok(RawSet)
    }
}

/// Builds the raw scene of `options`; returns it with its build time and, for the
/// notes, the bytes of Embree's copies of the vertices and indices.
#[cfg(feature = "embree")]
pub fn build(shapes: &[Shape], options: &AccelOptions) -> snell::Result<(RawScene, f64, usize, usize)> {
    let scene = RawScene::build(shapes, options)?;
    let info = scene.info();
    let geometry = scene.geometry_bytes();
    Ok((scene, info.build_seconds, info.memory_bytes, geometry))
}

/// Without Embree there is nothing to build (no raw configurations are listed).
#[cfg(not(feature = "embree"))]
pub fn build(_: &[Shape], _: &AccelOptions) -> snell::Result<(RawScene, f64, usize, usize)> {
    Err(snell::Error::BackendUnavailable("embree".into()))
}

/// Traces `kind` through the raw loop; how many rays hit or were occluded.
#[cfg(feature = "embree")]
pub fn trace(scene: &RawScene, kind: Kind, rays: &RawSet) -> usize {
    let rays = match kind {
        Kind::Base(Workload::Primary) => &rays.primary,
        Kind::Base(Workload::Shadow) => &rays.shadow,
        Kind::Base(Workload::Incoherent) => &rays.incoherent,
        Kind::Secondary => &rays.secondary,
        Kind::AreaShadow { .. } => return 0,
    };
    scene.trace(rays)
}

/// Without Embree there is no raw scene to trace.
#[cfg(not(feature = "embree"))]
pub fn trace(scene: &RawScene, _: Kind, _: &RawSet) -> usize {
    match *scene {}
}

/// The note on a raw scene's memory: what of its bytes per triangle are Embree's
/// copies of the geometry, which a program sharing its own arrays would not see counted.
pub fn memory_note(name: &str, memory: usize, geometry: usize, triangles: usize) -> String {
    let per = |b: usize| b as f64 / triangles.max(1) as f64;
    format!(
        "note: {name}: {:.1} B/tri, of which {:.1} are Embree's copies of the vertices and indices \
         (rtcSetNewGeometryBuffer); with shared buffers Embree would count {:.1}",
        per(memory),
        per(geometry),
        per(memory.saturating_sub(geometry))
    )
}

/// Fills each record's `vs_raw` ratios: its rate over its raw loop's on the same
/// workload, mesh and threads.
pub fn fill_ratios(records: &mut [Record]) {
    let raw: Vec<(String, &'static str, usize, usize, f64, f64)> = records
        .iter()
        .filter(|r| is_raw(&r.backend))
        .map(|r| (r.backend.clone(), r.workload, r.threads, r.triangles, r.mrays_per_s, r.mrays_per_cpu_s))
        .collect();
    for r in records.iter_mut() {
        let Some(base) = baseline(&r.backend) else { continue };
        let b = raw.iter().find(|b| b.0 == base && b.1 == r.workload && b.2 == r.threads && b.3 == r.triangles);
        r.vs_raw = b.map(|b| r.mrays_per_s / b.4);
        r.vs_raw_cpu = b.map(|b| r.mrays_per_cpu_s / b.5);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_configurations_follow_medium_quality_and_the_robust_flags() {
        let names = |q: &[BuildQuality], r: &[bool]| configs(q, r).into_iter().map(|c| c.0).collect::<Vec<_>>();
        if Backend::available().contains(&Backend::Embree) {
            assert_eq!(names(&[BuildQuality::Medium], &[true, false]), ["embree-raw-robust", "embree-raw"]);
            let (_, options) = &configs(&[BuildQuality::Low, BuildQuality::Medium], &[false])[0];
            assert_eq!((options.quality, options.robust, options.packet_width), (BuildQuality::Medium, false, Some(1)));
        }
        assert!(names(&[BuildQuality::Low, BuildQuality::High], &[true, false]).is_empty());
        assert_eq!(baseline("embree-medium"), Some("embree-raw"));
        assert_eq!(baseline("embree-medium-robust"), Some("embree-raw-robust"));
        assert_eq!(baseline("embree-medium-robust-packets"), None);
        assert_eq!(baseline("embree-high"), None);
        assert!(is_raw("embree-raw") && !is_raw("embree-medium"));
    }

    #[test]
    fn the_memory_note_splits_off_the_geometry() {
        let note = memory_note("embree-raw", 1000, 300, 10);
        assert!(note.contains("100.0 B/tri, of which 30.0"), "{note}");
        assert!(note.ends_with("would count 70.0"), "{note}");
    }
}
