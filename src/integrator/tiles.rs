//! The image in square tiles ([`TileGrid`]), rendered in parallel: every thread of the
//! pool takes the next tile in scanline order until none are left (or the render is
//! cancelled), so an interrupted render has its top rows done. A render may be asked for
//! some tiles only ([`RenderOptions::tiles`]: a part, or what a cut render left), and
//! hands the tiles it finished to [`RenderOptions::checkpoint`] now and then.
//!
//! Per tile, the camera rays of all its samples are generated first and intersected
//! together ([`Accel::intersect_batch`]: Embree traces them as ray packets), then each
//! pixel's samples are shaded: in RGB level by level, their shadow rays answered at the
//! end ([`Whitted::pixel`]), otherwise sample by sample, depth first; a pixel is the
//! mean of its samples (box filter).
//!
//! In spectral transport each camera sample k of a pixel's n² gets its own N
//! [`Wavelengths`], taken from the pixel's [`SpectralStrata`]: together they are a
//! rotated regular grid of n²·N wavelengths over 360–830 nm, each sample's hero (the
//! wavelength a dispersive refraction keeps) alone in its 1/n² of the spectrum and
//! uniform over the whole of it. The sample's spectrum is converted to XYZ and then
//! linear sRGB. Out-of-gamut colours keep their negative components in the film (the
//! EXR output is linear and keeps them); only the PNG output and the display clamp
//! ([`crate::shading::cie::clamp_gamut`]).

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use super::RenderOptions;
use super::camera::CameraRays;
use super::sampler::{SpectralStrata, pixel_samples, strata};
use super::stats::RenderStats;
use super::whitted::{Deferred, Primary, Stacks, Wavefront, Whitted};
use crate::accel::{Accel, Hit};
use crate::color::Rgb;
use crate::film::Film;
use crate::film::parts::{Tile, TileGrid};
use crate::geom::Ray;
use crate::shading::spectrum::{Spectrum, Wavelengths, capacity};

/// The seed of camera sample `k` of pixel (`x`, `y`) in an image `width` wide: what its
/// light samples draw from, the same in every render of the scene, whatever the tiles,
/// parts or threads.
fn sample_seed(x: u32, y: u32, width: u32, k: usize) -> u64 {
    let index = u64::from(y) * u64::from(width) + u64::from(x);
    crate::geom::SplitMix64(index ^ ((k as u64) << 40) ^ 0x11A7_5EED_0000_0000).next_u64()
}

/// Scratch buffers of one render thread, for spectra of capacity `C`
/// ([`capacity`]).
struct Scratch<const C: usize> {
    rays: Vec<Ray>,
    hits: Vec<Option<Hit>>,
    rgb: Stacks<Rgb>,
    /// The current pixel's record, when its shadow rays are answered together.
    deferred: Deferred<Rgb>,
    /// The current pixel's trees, traced level by level.
    wavefront: Wavefront,
    spectral: Stacks<Spectrum<C>>,
    /// The current camera sample's wavelengths (spectral transport).
    wavelengths: Option<Box<Wavelengths<C>>>,
    /// The current pixel's spectral strata.
    strata: SpectralStrata,
    pixels: Vec<Rgb>,
}

impl<const C: usize> Default for Scratch<C> {
    fn default() -> Self {
        Scratch {
            rays: Vec::new(),
            hits: Vec::new(),
            rgb: Stacks::default(),
            deferred: Deferred::default(),
            wavefront: Wavefront::default(),
            spectral: Stacks::default(),
            wavelengths: None,
            strata: SpectralStrata::default(),
            pixels: Vec::new(),
        }
    }
}

/// What every tile of one render shares.
struct Job<'a> {
    whitted: &'a Whitted<'a>,
    accel: &'a dyn Accel,
    camera: &'a CameraRays,
    width: u32,
    strata: u32,
    packets: bool,
    /// Pixels are traced level by level, their shadow rays answered together
    /// ([`Whitted::pixel`]; RGB transport only).
    by_level: bool,
    /// Wavelengths per camera sample; 0 for RGB transport.
    wavelengths: usize,
}

impl Job<'_> {
    /// Renders `tile` of the image into `scratch.pixels` (row-major within the tile).
    fn render_tile<const C: usize>(&self, tile: Tile, scratch: &mut Scratch<C>, stats: &mut RenderStats) {
        let n2 = (self.strata * self.strata) as usize;
        scratch.rays.clear();
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                let samples = pixel_samples(x, y, self.width, self.strata);
                scratch.rays.extend(samples.map(|(sx, sy)| self.camera.ray(sx, sy)));
            }
        }
        scratch.hits.clear();
        scratch.hits.resize(scratch.rays.len(), None);
        if self.packets {
            self.accel.intersect_batch(&scratch.rays, &mut scratch.hits);
        } else {
            for (ray, hit) in scratch.rays.iter().zip(scratch.hits.iter_mut()) {
                *hit = self.accel.intersect(ray);
            }
        }
        stats.camera_rays += scratch.rays.len() as u64;
        scratch.pixels.clear();
        let inv = 1.0 / n2 as f32;
        let cone = self.camera.cone();
        let pixels = (tile.y0..tile.y1).flat_map(|y| (tile.x0..tile.x1).map(move |x| (x, y)));
        for ((rays, hits), (x, y)) in scratch.rays.chunks(n2).zip(scratch.hits.chunks(n2)).zip(pixels) {
            let mut sum = Rgb::ZERO;
            if self.by_level {
                let d = &mut scratch.deferred;
                d.clear();
                let seed = |k| sample_seed(x, y, self.width, k);
                self.whitted.pixel((rays, hits), cone, seed, (d, &mut scratch.wavefront), stats);
                self.whitted.answer(d, stats);
                stats.pixels_by_level += 1;
                for l in d.radiances(&()) {
                    sum += l;
                }
                scratch.pixels.push(sum * inv);
                continue;
            }
            if self.wavelengths == 0 {
                for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
                    let camera = Primary { ray, hit: *hit, cone, seed: sample_seed(x, y, self.width, k) };
                    sum += self.whitted.radiance(camera, &(), &mut scratch.rgb, stats);
                }
                scratch.pixels.push(sum * inv);
                continue;
            }
            let index = u64::from(y) * u64::from(self.width) + u64::from(x);
            let n = self.wavelengths;
            scratch.strata.reset(index, n2, n);
            for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
                let u = scratch.strata.hero(k);
                let wl = scratch.wavelengths.get_or_insert_with(|| Box::new(Wavelengths::sample(n, u)));
                wl.resample(n, u);
                let camera = Primary { ray, hit: *hit, cone, seed: sample_seed(x, y, self.width, k) };
                let l = self.whitted.radiance(camera, &**wl, &mut scratch.spectral, stats);
                sum += wl.to_rgb(&l);
            }
            scratch.pixels.push(sum * inv);
        }
    }
}

/// What each pixel gets: samples per pixel (rounded to a square n²) and wavelengths
/// per camera sample (0 for RGB transport).
#[derive(Clone, Copy, Debug)]
pub(super) struct Sampling {
    pub spp: u32,
    pub wavelengths: usize,
}

/// Renders the tiles of `film` that the options ask for (all by default) on the current
/// rayon pool's threads, reporting each finished tile to the options' progress callback
/// and checkpointing as they ask. Returns the merged statistics (render time included)
/// and which tiles were rendered.
pub(super) fn render_tiles(
    whitted: &Whitted,
    accel: &dyn Accel,
    camera: &CameraRays,
    film: &mut Film,
    sampling: Sampling,
    options: &RenderOptions,
) -> (RenderStats, Vec<bool>) {
    let Sampling { spp, wavelengths } = sampling;
    let job = Job {
        whitted,
        accel,
        camera,
        width: film.width(),
        strata: strata(spp),
        packets: options.camera_packets,
        by_level: wavelengths == 0 && options.by_level && whitted.traces_by_level(),
        wavelengths,
    };
    match capacity(wavelengths) {
        4 => render_job::<4>(&job, film, options),
        8 => render_job::<8>(&job, film, options),
        16 => render_job::<16>(&job, film, options),
        32 => render_job::<32>(&job, film, options),
        _ => render_job::<{ crate::shading::spectrum::MAX_WAVELENGTHS }>(&job, film, options),
    }
}

/// [`render_tiles`] with spectra of capacity `C` (any, for RGB transport).
fn render_job<const C: usize>(job: &Job, film: &mut Film, options: &RenderOptions) -> (RenderStats, Vec<bool>) {
    let grid = TileGrid::new(film.width(), film.height(), options.tile_size);
    let wanted = |i: usize| options.tiles.as_ref().is_none_or(|m| m.get(i).copied().unwrap_or(false));
    let todo: Vec<(usize, Tile)> = (0..grid.len()).filter(|&i| wanted(i)).map(|i| (i, grid.tile(i))).collect();
    let next = AtomicUsize::new(0);
    let finished = AtomicU64::new(0);
    let shared = Mutex::new((std::mem::replace(film, Film::new(0, 0)), vec![false; grid.len()]));
    let total = Mutex::new(RenderStats { tiles_total: todo.len() as u64, ..RenderStats::default() });
    let cancelled = || options.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let start = Instant::now();
    let saved = Mutex::new(start);
    rayon::broadcast(|_| {
        let mut scratch = Scratch::<C>::default();
        let mut stats = RenderStats::default();
        while !cancelled() {
            let Some(&(index, tile)) = todo.get(next.fetch_add(1, Ordering::Relaxed)) else { break };
            job.render_tile(tile, &mut scratch, &mut stats);
            stats.tiles_done += 1;
            let snapshot = {
                let mut shared = lock(&shared);
                let (film, done) = &mut *shared;
                let mut pixels = scratch.pixels.iter();
                for y in tile.y0..tile.y1 {
                    for x in tile.x0..tile.x1 {
                        film.set_pixel(x, y, *pixels.next().unwrap_or(&Rgb::ZERO));
                    }
                }
                done[index] = true;
                // One thread at a time copies the image for a checkpoint, when one is due.
                options.checkpoint.as_ref().filter(|c| due(&saved, c.every)).map(|_| shared.clone())
            };
            if let (Some(checkpoint), Some((film, done))) = (&options.checkpoint, snapshot) {
                (checkpoint.save)(&film, &done);
            }
            if let Some(progress) = &options.progress {
                progress(finished.fetch_add(1, Ordering::Relaxed) + 1, todo.len() as u64);
            }
        }
        lock(&total).merge(&stats);
    });
    let (done_film, done) = shared.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    *film = done_film;
    let mut total = total.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    total.render_seconds = start.elapsed().as_secs_f64();
    (total, done)
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// True (and the clock reset) when `every` has passed since `last`.
fn due(last: &Mutex<Instant>, every: std::time::Duration) -> bool {
    let mut last = lock(last);
    let now = Instant::now();
    let due = now.duration_since(*last) >= every;
    if due {
        *last = now;
    }
    due
}
