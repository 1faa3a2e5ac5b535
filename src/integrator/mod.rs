//! Rendering a [`Scene`] with Whitted's recursive ray tracer (`whitted.rs`) into a
//! [`Film`].
//!
//! * Camera: pinhole or orthographic ([`camera`]); scenes without a camera get
//!   [`crate::scene::defaults::framing_camera`] around their bounds.
//! * Sampling: n×n stratified jittered samples per pixel, n = ⌈√spp⌉, box filter,
//!   seeded per pixel so that renders are deterministic (`sampler.rs`).
//! * Parallelism: 16×16 tiles on [`crate::accel::thread_pool`]`(settings.threads)`
//!   (`tiles.rs`); progress reported per tile to a callback; cancellation at tile
//!   granularity.
//! * Transport: RGB, or spectral with N wavelengths per camera sample and hero-wavelength
//!   dispersion: one `Whitted` integrator generic over the [`crate::shading::radiance::Radiance`]
//!   it carries (`whitted.rs`), chosen by [`transport`] from the scene's
//!   [`SpectralMode`]: `auto` goes spectral only when a material is dispersive.
//! * Statistics: rays by kind, cut branches, TIR events, depth, time ([`RenderStats`]).
//! * Warnings: what the render approximates, returned in [`Render::warnings`].
//!
//! ```no_run
//! # fn main() -> snell::Result<()> {
//! let scene = snell::scene::builtin::showcase();
//! let render = snell::integrator::render(&scene, &Default::default())?;
//! render.film.write(std::path::Path::new("showcase.png"))?;
//! println!("{}", render.stats);
//! # Ok(()) }
//! ```

pub mod camera;
pub mod dispersion;
pub mod extent;
pub mod memory;
pub(crate) mod sampler;
pub(crate) mod stats;
pub(crate) mod tiles;
mod warnings;
pub(crate) mod whitted;

pub use stats::{RayKind, RenderStats};

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[cfg(doc)]
use crate::Error;
use crate::Result;
use crate::accel::{self, Accel, AccelInfo, AccelOptions, Backend};
use crate::film::Film;
use crate::scene::settings::{DispersionMode, SpectralMode};
use crate::scene::{RenderSettings, Scene};

/// Called from the render threads each time a tile is finished, with the tiles done
/// so far and the tiles in all (for a progress bar; it should return quickly).
pub type Progress = Arc<dyn Fn(u64, u64) + Send + Sync>;

/// How to run a render (the scene's [`RenderSettings`] say what to render).
#[derive(Clone)]
pub struct RenderOptions {
    /// Told of every finished tile ([`Progress`]); `None`: nobody is.
    pub progress: Option<Progress>,
    /// Set to stop the render after the tiles in progress; the rest stay black and
    /// [`Render::is_complete`] is false.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Intersect each tile's camera rays with [`Accel::intersect_batch`] (Embree
    /// packets) rather than one by one.
    pub camera_packets: bool,
    /// Trace each pixel's ray trees level by level (its camera samples' hits, then all
    /// the rays they reflect and refract, and so on) and answer its shadow rays at the
    /// end, together (Embree's packets), rather than each camera sample depth first
    /// with every shadow ray answered at once: the same image, bit for bit. RGB
    /// transport without transmissive shadows only; the rest is always depth first.
    pub by_level: bool,
    /// Tile edge in pixels.
    pub tile_size: u32,
    /// Which tiles of the image to render, by index in scanline order
    /// ([`crate::film::parts::TileGrid`]); `None`: all. The rest stay black: a part of
    /// a render farm's image, or the tiles a cut render left.
    pub tiles: Option<Arc<[bool]>>,
    /// Told of the image and the tiles finished so far, now and then.
    pub checkpoint: Option<Checkpoint>,
}

/// A render's checkpoints: at most every `every`, a render thread that has just
/// finished a tile hands a copy of the image and of the tiles rendered (by index) to
/// `save`, so that a process killed outright loses at most that much work.
#[derive(Clone)]
pub struct Checkpoint {
    /// Least time between two checkpoints.
    pub every: std::time::Duration,
    /// Keeps a checkpoint (writes it to a file); called from a render thread, while the
    /// others go on.
    pub save: SaveCheckpoint,
}

/// What keeps a [`Checkpoint`]: given the image and which tiles (by index) are done.
pub type SaveCheckpoint = Arc<dyn Fn(&Film, &[bool]) + Send + Sync>;

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            progress: None,
            cancel: None,
            camera_packets: true,
            by_level: true,
            tile_size: 16,
            tiles: None,
            checkpoint: None,
        }
    }
}

impl std::fmt::Debug for RenderOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderOptions")
            .field("progress", &self.progress.as_ref().map(|_| "callback"))
            .field("cancel", &self.cancel)
            .field("camera_packets", &self.camera_packets)
            .field("by_level", &self.by_level)
            .field("tile_size", &self.tile_size)
            .field("tiles", &self.tiles.as_ref().map(|t| t.iter().filter(|b| **b).count()))
            .field("checkpoint", &self.checkpoint.as_ref().map(|c| c.every))
            .finish()
    }
}

/// A finished (or cancelled) render.
#[derive(Clone, Debug)]
pub struct Render {
    /// The image, linear RGB.
    pub film: Film,
    /// What was traced and how long it took.
    pub stats: RenderStats,
    /// The accelerator that answered the rays.
    pub accel: AccelInfo,
    /// What the render could not do exactly as asked, and did instead, one line each:
    /// spp that is not a square (rounded up), a camera made for another aspect ratio
    /// than the image's, an orthographic view that stretches the image, a texture on a
    /// UV set past the last one kept; and, from [`render`]'s build, `quality = low` on
    /// our BVH and `threads` with Embree's build. The library prints nothing.
    pub warnings: Vec<String>,
    /// Which tiles of the image this render rendered, by index in scanline order
    /// ([`crate::film::parts::TileGrid`]).
    pub rendered: Vec<bool>,
}

impl Render {
    /// True when every tile asked for was rendered (false after a cancellation).
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.stats.tiles_done == self.stats.tiles_total
    }
}

/// The accelerator options the settings ask for: `accel` (the build's default when
/// `None`) and the build `quality` (Embree's; spatial splits for our BVH at `High`).
#[must_use]
pub fn accel_options(settings: &RenderSettings) -> AccelOptions {
    AccelOptions {
        backend: settings.accel.unwrap_or_else(Backend::default_for_build),
        quality: settings.quality,
        ..AccelOptions::default()
    }
}

/// Wavelengths per camera sample when `spectral = "auto"` finds a material that needs
/// them (dispersive or iridescent).
pub const AUTO_WAVELENGTHS: u32 = 16;

/// The transport the scene needs: (wavelengths per camera sample, 0 for RGB; the reason,
/// one line). "Model only what the scene requires": `auto` renders RGB, at no spectral
/// cost, unless a material has a dispersive IOR or a thin film
/// ([`crate::shading::material::Model::needs_spectral`]); `rgb` and N force either.
#[must_use]
pub fn transport(scene: &Scene) -> (u32, String) {
    let spectral = scene.materials.iter().find_map(|m| Some((m, m.model.needs_spectral()?)));
    let rgb_nm = crate::shading::ior::RGB_WAVELENGTH_NM;
    match (scene.settings.spectral, spectral) {
        (SpectralMode::Auto, Some((m, why))) => (
            AUTO_WAVELENGTHS,
            format!("spectral, {AUTO_WAVELENGTHS} wavelengths per sample (auto: material '{}' is {why})", m.name),
        ),
        (SpectralMode::Auto, None) => (0, "RGB (auto: no dispersive or iridescent material)".into()),
        (SpectralMode::Rgb, Some((m, "dispersive"))) => (
            0,
            format!("RGB (forced: spectral = rgb; '{}' and other dispersive IORs evaluated at {rgb_nm} nm)", m.name),
        ),
        (SpectralMode::Rgb, Some((m, _))) => (
            0,
            format!(
                "RGB (forced: spectral = rgb; the thin film of '{}' and any other by the glTF extension's RGB approximation)",
                m.name
            ),
        ),
        (SpectralMode::Rgb, None) => (0, "RGB (forced: spectral = rgb)".into()),
        (SpectralMode::Wavelengths(n), _) => {
            (n, format!("spectral, {n} wavelengths per sample (forced: spectral = {n})"))
        }
    }
}

/// Builds the accelerator the scene's settings ask for and renders the scene, rebased
/// on its camera first when `camera_relative` asks for it ([`Scene::camera_relative`]).
///
/// # Errors
/// [`Error::Setting`] for settings out of range ([`RenderSettings::check`]);
/// [`Error::Invalid`] for invalid camera or material references, or a scene beyond
/// what f32 renders ([`extent::check_scene`]); [`Error::BackendUnavailable`] or
/// [`Error::Embree`] from the build.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<Render> {
    scene.settings.check()?;
    extent::check_scene(scene)?;
    memory::check(scene)?;
    // Rebased on the camera when the settings ask for it: a copy, which callers that
    // own the scene avoid by calling `Scene::camera_relative` first.
    let rebased = scene.camera_relative_target().map(|to| {
        let mut copy = scene.clone();
        copy.rebase(to);
        copy
    });
    let scene = rebased.as_ref().unwrap_or(scene);
    if rebased.is_some() {
        extent::check_scene(scene)?;
    }
    let pool = accel::thread_pool(scene.settings.threads)?;
    let start = Instant::now();
    let accel =
        pool.install(|| accel::build_instanced(&scene.shapes, &scene.instances, &accel_options(&scene.settings)))?;
    let build_seconds = start.elapsed().as_secs_f64();
    let mut render = render_on(&pool, scene, accel.as_ref(), options)?;
    render.stats.build_seconds = build_seconds;
    render.warnings.extend(warnings::of_build(&scene.settings, render.accel.backend));
    Ok(render)
}

/// Renders `scene` with an accelerator already built over `scene.shapes` and
/// `scene.instances` ([`accel::build_instanced`]; on a new
/// [`accel::thread_pool`]), in the scene's coordinates as they are (rebase it first
/// with [`Scene::camera_relative`] to render camera-relative); `build_seconds` stays 0,
/// and the warnings are the scene's alone (none about a build the caller made).
///
/// # Errors
/// As [`render`], without the build's.
pub fn render_with(scene: &Scene, accel: &dyn Accel, options: &RenderOptions) -> Result<Render> {
    scene.settings.check()?;
    extent::check_scene(scene)?;
    let pool = accel::thread_pool(scene.settings.threads)?;
    render_on(&pool, scene, accel, options)
}

fn render_on(pool: &rayon::ThreadPool, scene: &Scene, accel: &dyn Accel, options: &RenderOptions) -> Result<Render> {
    let s = &scene.settings;
    let camera_def = crate::scene::defaults::render_camera(scene);
    let camera = camera::CameraRays::new(&camera_def, s.width, s.height)?;
    let mut whitted = whitted::Whitted::new(scene, accel)?;
    let warnings = warnings::of_scene(scene);
    let (wavelengths, why) = transport(scene);
    // Without a dispersive material (an iridescent scene, or spectral forced) no
    // refraction parts the wavelengths: `auto` has nothing to choose, so no pre-pass
    // and no line; a forced mode is still reported as asked.
    let dispersive = scene.materials.iter().any(|m| m.model.is_dispersive());
    let (split, dispersion) = if wavelengths > 0 && (dispersive || s.dispersion != DispersionMode::Auto) {
        let n = wavelengths as usize;
        let prepass = || dispersion::estimate(scene, &whitted, accel, &camera_def, n, options.cancel.clone());
        dispersion::choose(s.dispersion, n, || pool.install(prepass))?
    } else {
        (false, String::new())
    };
    whitted.set_split(split);
    let mut film = Film::new(s.width, s.height);
    let (mut stats, rendered) = pool.install(|| {
        let sampling = tiles::Sampling { spp: s.spp, wavelengths: wavelengths as usize };
        tiles::render_tiles(&whitted, accel, &camera, &mut film, sampling, options)
    });
    stats.wavelengths = wavelengths;
    stats.transport = why;
    stats.dispersion = dispersion;
    stats.frame = scene.frame_note();
    stats.lights = whitted.mesh_light_note();
    Ok(Render { film, stats, accel: accel.info(), warnings, rendered })
}
