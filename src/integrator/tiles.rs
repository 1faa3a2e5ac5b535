//! The image in square tiles, rendered in parallel: every thread of the pool takes the
//! next tile in scanline order until none are left (or the render is cancelled), so an
//! interrupted render has its top rows done.
//!
//! Per tile, the camera rays of all its samples are generated first and intersected
//! together ([`Accel::intersect_batch`]: Embree traces them as ray packets), then each
//! sample is shaded; a pixel is the mean of its samples (box filter).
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
use super::whitted::{Primary, Stacks, Whitted};
use crate::accel::{Accel, Hit};
use crate::color::Rgb;
use crate::film::Film;
use crate::geom::Ray;
use crate::shading::spectrum::{Spectrum, Wavelengths, capacity};

/// A rectangle of pixels, `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

/// The tiles of a `width`×`height` image, `size` pixels square (smaller at the right
/// and bottom edges), in scanline order.
#[must_use]
pub fn tiles(width: u32, height: u32, size: u32) -> Vec<Tile> {
    let size = size.max(1);
    let mut out = Vec::new();
    for y0 in (0..height).step_by(size as usize) {
        for x0 in (0..width).step_by(size as usize) {
            out.push(Tile { x0, y0, x1: (x0 + size).min(width), y1: (y0 + size).min(height) });
        }
    }
    out
}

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

/// Renders every tile of `film` on the current rayon pool's threads, reporting each
/// finished tile to the options' progress callback. Returns the merged statistics
/// (render time included).
pub(super) fn render_tiles(
    whitted: &Whitted,
    accel: &dyn Accel,
    camera: &CameraRays,
    film: &mut Film,
    sampling: Sampling,
    options: &RenderOptions,
) -> RenderStats {
    let Sampling { spp, wavelengths } = sampling;
    let job = Job {
        whitted,
        accel,
        camera,
        width: film.width(),
        strata: strata(spp),
        packets: options.camera_packets,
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
fn render_job<const C: usize>(job: &Job, film: &mut Film, options: &RenderOptions) -> RenderStats {
    let (width, height) = (film.width(), film.height());
    let all = tiles(width, height, options.tile_size);
    let next = AtomicUsize::new(0);
    let finished = AtomicU64::new(0);
    let shared_film = Mutex::new(std::mem::replace(film, Film::new(0, 0)));
    let total = Mutex::new(RenderStats { tiles_total: all.len() as u64, ..RenderStats::default() });
    let cancelled = || options.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let start = Instant::now();
    rayon::broadcast(|_| {
        let mut scratch = Scratch::<C>::default();
        let mut stats = RenderStats::default();
        while !cancelled() {
            let Some(&tile) = all.get(next.fetch_add(1, Ordering::Relaxed)) else { break };
            job.render_tile(tile, &mut scratch, &mut stats);
            stats.tiles_done += 1;
            {
                let mut film = shared_film.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                let mut pixels = scratch.pixels.iter();
                for y in tile.y0..tile.y1 {
                    for x in tile.x0..tile.x1 {
                        film.set_pixel(x, y, *pixels.next().unwrap_or(&Rgb::ZERO));
                    }
                }
            }
            if let Some(progress) = &options.progress {
                progress(finished.fetch_add(1, Ordering::Relaxed) + 1, all.len() as u64);
            }
        }
        total.lock().unwrap_or_else(std::sync::PoisonError::into_inner).merge(&stats);
    });
    *film = shared_film.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    let mut total = total.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    total.render_seconds = start.elapsed().as_secs_f64();
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_image_once() {
        let t = tiles(37, 20, 16);
        assert_eq!(t.len(), 3 * 2);
        assert_eq!(t[2], Tile { x0: 32, y0: 0, x1: 37, y1: 16 });
        assert_eq!(t[5], Tile { x0: 32, y0: 16, x1: 37, y1: 20 });
        let area: u32 = t.iter().map(|t| (t.x1 - t.x0) * (t.y1 - t.y0)).sum();
        assert_eq!(area, 37 * 20);
    }
}
