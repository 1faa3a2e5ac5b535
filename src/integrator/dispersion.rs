//! What a dispersive refraction does in spectral transport ([`DispersionMode`]): the
//! hero wavelength goes on alone (one ray, weighted ×N: unbiased, noisy in colour) or
//! every wavelength on its own ray (N rays: every sample sees all N wavelengths), and
//! how `auto` chooses between them.
//!
//! # The `auto` rule
//!
//! A pre-pass renders the scene with hero dispersion at 1/8 of the width and height
//! and 1 sample per pixel (1/64 of the pixels, at 1/n² of their samples: a fraction
//! of a percent of the render) and measures
//!
//! * the share s of camera samples whose ray tree meets a dispersive refraction, and
//! * the cost a split would add: every ray traced on a one-wavelength branch would be
//!   traced N times instead of once, so the split renders r = 1 + (N − 1)·h/T times
//!   the rays of the hero render, h of its T rays carrying one wavelength (exact for
//!   the rays, up to the cutoff's decisions).
//!
//! It splits when s ≥ [`SPLIT_MIN_SHARE`] and r ≤ [`SPLIT_MAX_COST`]: where dispersion
//! is a visible part of the picture, at a cost the same time spent on more samples
//! would not match (see `docs/tradeoff/`). Otherwise hero: a scene dominated by
//! non-dispersive paths gains little from the split, and one whose dispersive paths
//! are long (a gem's many internal reflections, each traced N times) pays more for it
//! than more samples would.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use super::RenderOptions;
use super::camera::CameraRays;
use super::tiles::{self, Sampling};
use super::whitted::Whitted;
use crate::Result;
use crate::accel::Accel;
use crate::film::Film;
use crate::scene::Scene;
use crate::scene::camera::Camera;
use crate::scene::settings::DispersionMode;

/// `auto` splits only where at least this share of the camera samples meets a
/// dispersive refraction.
pub const SPLIT_MIN_SHARE: f64 = 0.02;

/// `auto` splits only where the split would trace at most this many times the rays of
/// the hero render.
pub const SPLIT_MAX_COST: f64 = 16.0;

/// What the pre-pass of `auto` measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Share of camera samples whose ray tree met a dispersive refraction.
    pub share: f64,
    /// Rays a split render would trace over the hero render's.
    pub cost: f64,
}

impl Estimate {
    /// The rule: split when `share` ≥ [`SPLIT_MIN_SHARE`] and `cost` ≤
    /// [`SPLIT_MAX_COST`].
    #[must_use]
    pub fn splits(&self) -> bool {
        self.share >= SPLIT_MIN_SHARE && self.cost <= SPLIT_MAX_COST
    }
}

/// Whether the render splits dispersive refractions per wavelength, and why (one line
/// for the statistics), for `mode` and `n` wavelengths per sample; `estimate` runs
/// the pre-pass, only for [`DispersionMode::Auto`].
///
/// # Errors
/// The pre-pass's.
pub(super) fn choose(
    mode: DispersionMode,
    n: usize,
    estimate: impl FnOnce() -> Result<Estimate>,
) -> Result<(bool, String)> {
    Ok(match mode {
        DispersionMode::Hero => (false, "hero: the refracted ray keeps the hero wavelength (forced)".into()),
        DispersionMode::Split => (true, format!("split: a dispersive refraction goes on as {n} rays (forced)")),
        DispersionMode::Auto => {
            let e = estimate()?;
            let (share, cost) = (100.0 * e.share, e.cost);
            let split = e.splits();
            let why = if split {
                format!("{share:.1}% of camera samples refract dispersively, and splitting costs ×{cost:.1} rays")
            } else if e.share < SPLIT_MIN_SHARE {
                format!("only {share:.1}% of camera samples refract dispersively")
            } else {
                format!(
                    "splitting would cost ×{cost:.1} rays, over ×{SPLIT_MAX_COST}; {share:.1}% of camera samples refract dispersively; dispersion = \"split\" forces it"
                )
            };
            let what = if split { format!("split into {n} rays") } else { "hero".into() };
            (split, format!("{what} (auto: {why})"))
        }
    })
}

/// The pre-pass of `auto`: `whitted` (in hero mode) renders `scene` with `camera` and
/// `n` wavelengths at 1/8 of the image's width and height, 1 sample per pixel, on the
/// current thread pool.
///
/// # Errors
/// From the pre-pass's camera ([`CameraRays::new`]).
pub(super) fn estimate(
    scene: &Scene,
    whitted: &Whitted,
    accel: &dyn Accel,
    camera: &Camera,
    n: usize,
    cancel: Option<Arc<AtomicBool>>,
) -> Result<Estimate> {
    let s = &scene.settings;
    let (w, h) = ((s.width / 8).max(1), (s.height / 8).max(1));
    let rays = CameraRays::new(camera, w, h)?;
    let mut film = Film::new(w, h);
    let options = RenderOptions { cancel, ..RenderOptions::default() };
    let (stats, _) =
        tiles::render_tiles(whitted, accel, &rays, &mut film, Sampling { spp: 1, wavelengths: n }, &options);
    let samples = stats.camera_rays.max(1) as f64;
    let total = stats.total_rays().max(1) as f64;
    Ok(Estimate {
        share: stats.dispersed_samples as f64 / samples,
        cost: 1.0 + (n as f64 - 1.0) * stats.single_wavelength_rays as f64 / total,
    })
}
