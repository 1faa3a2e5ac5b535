//! Per-render statistics: what was traced, what was cut, and where the time went.
//!
//! Counted per tile without synchronisation and summed when the tile is done.

use std::fmt;

/// Kinds of rays, as counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    /// From the camera.
    Camera,
    /// Toward a light (every query of a transmissive-shadow walk counts).
    Shadow,
    /// Mirror directions: mirrors, Phong's mirror term, dielectric reflection and TIR.
    Reflection,
    /// Refracted (and thin-walled pass-through) rays.
    Refraction,
}

/// Counters of one render (or one tile of it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Camera rays traced.
    pub camera_rays: u64,
    /// Shadow ray queries.
    pub shadow_rays: u64,
    /// Of the shadow rays, those answered in batches ([`crate::accel::Accel::occluded_batch`],
    /// Embree's packets): a light's samples at one point, or a pixel's rays toward one light.
    pub batched_shadow_rays: u64,
    /// Pixels whose ray trees were traced level by level, their shadow rays answered
    /// at the end ([`crate::integrator::RenderOptions::by_level`]).
    pub pixels_by_level: u64,
    /// Reflected rays traced.
    pub reflection_rays: u64,
    /// Refracted rays traced.
    pub refraction_rays: u64,
    /// Branches not traced because their throughput (max over channels) fell under the
    /// scene's `throughput_cutoff`.
    pub cut_branches: u64,
    /// Branches not traced because they would exceed `max_depth`.
    pub depth_limited: u64,
    /// Total internal reflections.
    pub tir_events: u64,
    /// Refractions at dispersive interfaces where the wavelengths parted (spectral
    /// transport): the hero went on alone, or each wavelength on its own ray.
    pub hero_splits: u64,
    /// Camera samples whose ray tree met such a refraction.
    pub dispersed_samples: u64,
    /// Rays traced on branches that carry one wavelength (after a dispersive
    /// refraction): each branch's own ray and the shadow and child rays it spawned.
    pub single_wavelength_rays: u64,
    /// Deepest recursion level of any traced ray (camera rays are level 0).
    pub max_depth_reached: u32,
    /// Tiles rendered.
    pub tiles_done: u64,
    /// Tiles in the image.
    pub tiles_total: u64,
    /// Wavelengths per camera sample (0: RGB transport).
    pub wavelengths: u32,
    /// The transport chosen and why, one line (e.g. "spectral, 16 wavelengths (auto:
    /// material 'glass' is dispersive)").
    pub transport: String,
    /// What dispersive refractions did and why, one line (empty in RGB transport).
    pub dispersion: String,
    /// The emitting meshes the render sampled as a light, one line (empty without).
    pub lights: String,
    /// Where the render's coordinates were centred, when not on the user's origin
    /// ([`crate::scene::rebase`]).
    pub frame: String,
    /// Wall-clock seconds building the acceleration structure (0 if given one).
    pub build_seconds: f64,
    /// Wall-clock seconds rendering the tiles.
    pub render_seconds: f64,
}

impl RenderStats {
    /// Counts one ray of `kind`.
    #[inline]
    pub fn count(&mut self, kind: RayKind) {
        match kind {
            RayKind::Camera => self.camera_rays += 1,
            RayKind::Shadow => self.shadow_rays += 1,
            RayKind::Reflection => self.reflection_rays += 1,
            RayKind::Refraction => self.refraction_rays += 1,
        }
    }

    /// Rays of every kind.
    #[must_use]
    pub fn total_rays(&self) -> u64 {
        self.camera_rays + self.shadow_rays + self.reflection_rays + self.refraction_rays
    }

    /// Million rays per second of render time (all kinds, shading included).
    #[must_use]
    pub fn mrays_per_second(&self) -> f64 {
        if self.render_seconds > 0.0 { self.total_rays() as f64 / self.render_seconds / 1e6 } else { 0.0 }
    }

    /// Adds the counters of `other` (a tile) to these; keeps the deeper depth.
    pub fn merge(&mut self, other: &RenderStats) {
        self.camera_rays += other.camera_rays;
        self.shadow_rays += other.shadow_rays;
        self.batched_shadow_rays += other.batched_shadow_rays;
        self.pixels_by_level += other.pixels_by_level;
        self.reflection_rays += other.reflection_rays;
        self.refraction_rays += other.refraction_rays;
        self.cut_branches += other.cut_branches;
        self.depth_limited += other.depth_limited;
        self.tir_events += other.tir_events;
        self.hero_splits += other.hero_splits;
        self.dispersed_samples += other.dispersed_samples;
        self.single_wavelength_rays += other.single_wavelength_rays;
        self.max_depth_reached = self.max_depth_reached.max(other.max_depth_reached);
        self.tiles_done += other.tiles_done;
    }
}

fn mega(n: u64) -> String {
    if n >= 1_000_000 { format!("{:.2}M", n as f64 / 1e6) } else { n.to_string() }
}

impl fmt::Display for RenderStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.transport.is_empty() {
            writeln!(f, "transport: {}", self.transport)?;
        }
        if !self.dispersion.is_empty() {
            writeln!(f, "dispersion: {}", self.dispersion)?;
        }
        if !self.frame.is_empty() {
            writeln!(f, "frame: {}", self.frame)?;
        }
        if !self.lights.is_empty() {
            writeln!(f, "lights: {}", self.lights)?;
        }
        writeln!(
            f,
            "rays: {} camera, {} shadow, {} reflection, {} refraction ({} total, {:.2} Mrays/s)",
            mega(self.camera_rays),
            mega(self.shadow_rays),
            mega(self.reflection_rays),
            mega(self.refraction_rays),
            mega(self.total_rays()),
            self.mrays_per_second()
        )?;
        writeln!(
            f,
            "branches: {} cut by the throughput cutoff, {} by max depth; {} TIR events; deepest ray {}",
            self.cut_branches, self.depth_limited, self.tir_events, self.max_depth_reached
        )?;
        if self.wavelengths > 0 {
            writeln!(
                f,
                "spectral: {} dispersive refractions parted the wavelengths, in {} camera samples; {} rays carried one wavelength",
                self.hero_splits,
                self.dispersed_samples,
                mega(self.single_wavelength_rays)
            )?;
        }
        write!(
            f,
            "time: build {:.3} s, render {:.3} s ({}/{} tiles)",
            self.build_seconds, self.render_seconds, self.tiles_done, self.tiles_total
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_merge_and_rate() {
        let mut a = RenderStats::default();
        a.count(RayKind::Camera);
        a.count(RayKind::Shadow);
        a.count(RayKind::Shadow);
        let mut b = RenderStats { tir_events: 2, max_depth_reached: 5, ..RenderStats::default() };
        b.count(RayKind::Refraction);
        a.merge(&b);
        assert_eq!((a.total_rays(), a.tir_events, a.max_depth_reached), (4, 2, 5));
        a.render_seconds = 2.0;
        assert_eq!(a.mrays_per_second(), 2e-6);
        assert!(a.to_string().contains("2 shadow"));
    }
}
