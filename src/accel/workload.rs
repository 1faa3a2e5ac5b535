//! Ray workloads for measuring backends: coherent camera rays, shadow rays toward a
//! point light or a quad light, and incoherent rays leaving surface points in random
//! directions.
//!
//! Used by `snell bench`, the criterion benches and the agreement tests, so that all
//! three measure and compare the same rays.

use glam::Vec3;

use super::Accel;
use crate::geom::{Aabb, Ray, SplitMix64};

/// Which kind of rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Workload {
    /// Camera rays of a pinhole camera framing the scene, in 8×8 pixel tiles.
    Primary,
    /// From each primary hit toward a point light above and in front of the scene.
    Shadow,
    /// From each primary hit, in a uniformly random direction on the sphere.
    Incoherent,
}

impl Workload {
    /// Every workload, in report order.
    pub const ALL: [Workload; 3] = [Workload::Primary, Workload::Shadow, Workload::Incoherent];

    /// The name used in reports and JSON.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Workload::Primary => "primary",
            Workload::Shadow => "shadow",
            Workload::Incoherent => "incoherent",
        }
    }
}

/// Camera rays of a `width`×`height` pinhole camera looking at `bounds` from the front
/// (+z) and slightly above, 40° horizontal field of view, ordered in 8×8 tiles.
#[must_use]
pub fn primary_rays(bounds: &Aabb, width: usize, height: usize) -> Vec<Ray> {
    let center = bounds.center();
    let radius = 0.5 * bounds.extent().length().max(f32::MIN_POSITIVE);
    let fov = 40f32.to_radians();
    let distance = radius / (0.5 * fov).sin();
    let eye = center + distance * Vec3::new(0.0, 0.35, 1.0).normalize();
    let forward = (center - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let half_w = (0.5 * fov).tan();
    let half_h = half_w * height as f32 / width as f32;
    let mut rays = Vec::with_capacity(width * height);
    for ty in (0..height).step_by(8) {
        for tx in (0..width).step_by(8) {
            for y in ty..(ty + 8).min(height) {
                for x in tx..(tx + 8).min(width) {
                    let sx = (2.0 * (x as f32 + 0.5) / width as f32 - 1.0) * half_w;
                    let sy = (1.0 - 2.0 * (y as f32 + 0.5) / height as f32) * half_h;
                    rays.push(Ray::new(eye, (forward + sx * right + sy * up).normalize()));
                }
            }
        }
    }
    rays
}

/// Surface points of the scene seen by `camera` rays: each hit point with its unit
/// geometric normal turned toward the camera.
#[must_use]
pub fn surface_points(accel: &dyn Accel, camera: &[Ray]) -> Vec<(Vec3, Vec3)> {
    camera
        .iter()
        .filter_map(|r| {
            let h = accel.intersect(r)?;
            let n = if h.ng.dot(r.d) > 0.0 { -h.ng } else { h.ng };
            Some((r.at(h.t), n))
        })
        .collect()
}

/// An origin a little off the surface at `p` (normal `n`), scaled to the magnitude of
/// `p`, so that rays leaving it do not hit their own triangle.
#[inline]
#[must_use]
pub fn offset_origin(p: Vec3, n: Vec3) -> Vec3 {
    p + n * (1e-4 * (1.0 + p.abs().max_element()))
}

/// Shadow rays from each surface point toward a point light placed above and in front
/// of `bounds`; each ray's range ends at the light (`t_max = 1`, direction unnormalized).
#[must_use]
pub fn shadow_rays(bounds: &Aabb, points: &[(Vec3, Vec3)]) -> Vec<Ray> {
    let light = bounds.center() + bounds.extent().length() * Vec3::new(0.3, 1.0, 0.6);
    points
        .iter()
        .map(|&(p, n)| {
            let o = offset_origin(p, n);
            Ray::with_range(o, light - o, 0.0, 1.0)
        })
        .collect()
}

/// Shadow rays from surface points toward a quad light, `per_point` consecutive rays
/// per point (what [`trace_area_shadow`] batches).
#[derive(Clone, Debug, Default)]
pub struct AreaShadow {
    /// The rays, point by point.
    pub rays: Vec<Ray>,
    /// Rays per surface point (at least 1).
    pub per_point: usize,
}

/// The quad light of [`area_shadow_rays`]: its corner and two edges. Centred where
/// [`shadow_rays`] puts its point light, horizontal (facing down at the scene), its
/// sides a quarter of the bounds' diagonal.
#[must_use]
pub fn area_light(bounds: &Aabb) -> (Vec3, Vec3, Vec3) {
    let diagonal = bounds.extent().length();
    let center = bounds.center() + diagonal * Vec3::new(0.3, 1.0, 0.6);
    let side = 0.25 * diagonal;
    let (u, v) = (side * Vec3::X, side * Vec3::Z);
    (center - 0.5 * (u + v), u, v)
}

/// From each surface point, `per_point` shadow rays toward [`area_light`], one per
/// stratum of a ⌈√n⌉-column grid over the quad, jittered (seeded SplitMix64); each
/// ray's range ends just before its light point (`t_max = 1 − 10⁻⁴`, direction
/// unnormalized), so a light that is geometry would not occlude itself.
#[must_use]
pub fn area_shadow_rays(bounds: &Aabb, points: &[(Vec3, Vec3)], per_point: usize, seed: u64) -> AreaShadow {
    let per_point = per_point.max(1);
    let (corner, u, v) = area_light(bounds);
    let cols = per_point.isqrt() + usize::from(per_point.isqrt().pow(2) < per_point);
    let rows = per_point.div_ceil(cols);
    let mut rng = SplitMix64(seed);
    let mut rays = Vec::with_capacity(points.len() * per_point);
    for &(p, n) in points {
        let o = offset_origin(p, n);
        for i in 0..per_point {
            let su = ((i % cols) as f32 + rng.next_f32()) / cols as f32;
            let sv = ((i / cols) as f32 + rng.next_f32()) / rows as f32;
            let q = corner + su * u + sv * v;
            rays.push(Ray::with_range(o, q - o, 0.0, 1.0 - 1e-4));
        }
    }
    AreaShadow { rays, per_point }
}

/// Traces an [`AreaShadow`] workload on the current rayon pool, whole points to a
/// chunk of about 256 rays; returns how many rays were occluded. `batch`: each
/// point's rays as one [`Accel::occluded_batch`]; otherwise one [`Accel::occluded`]
/// per ray.
pub fn trace_area_shadow(accel: &dyn Accel, work: &AreaShadow, batch: bool) -> usize {
    use rayon::prelude::*;
    let n = work.per_point.max(1);
    let chunk = n * (256 / n).max(1);
    work.rays
        .par_chunks(chunk)
        .map(|chunk| {
            if !batch {
                return chunk.iter().filter(|r| accel.occluded(r)).count();
            }
            let mut answers = vec![false; n];
            chunk
                .chunks(n)
                .map(|point| {
                    let out = &mut answers[..point.len()];
                    accel.occluded_batch(point, out);
                    out.iter().filter(|&&o| o).count()
                })
                .sum()
        })
        .sum()
}

/// From each surface point, a ray in a uniformly random direction (seeded SplitMix64).
#[must_use]
pub fn incoherent_rays(points: &[(Vec3, Vec3)], seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    points
        .iter()
        .map(|&(p, n)| {
            let d = rng.unit_vector();
            let d = if d.dot(n) < 0.0 { -d } else { d };
            Ray::new(offset_origin(p, n), d)
        })
        .collect()
}

/// Rays per rayon task in [`trace`] (and in Embree's raw baseline loops).
pub const CHUNK: usize = 256;

/// Traces `rays` as workload `kind` on the current rayon pool, in chunks of [`CHUNK`] rays;
/// returns how many hit (or, for shadow rays, were occluded). Camera rays go through
/// [`Accel::intersect_batch`] (packets, where the backend has them), the others one
/// by one.
pub fn trace(accel: &dyn Accel, kind: Workload, rays: &[Ray]) -> usize {
    use rayon::prelude::*;
    rays.par_chunks(CHUNK)
        .map(|chunk| match kind {
            Workload::Primary => {
                let mut hits = [None; CHUNK];
                accel.intersect_batch(chunk, &mut hits[..chunk.len()]);
                hits.iter().filter(|h| h.is_some()).count()
            }
            Workload::Shadow => chunk.iter().filter(|r| accel.occluded(r)).count(),
            Workload::Incoherent => chunk.iter().filter(|r| accel.intersect(r).is_some()).count(),
        })
        .sum()
}
