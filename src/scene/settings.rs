//! Render settings: from the scene file, overridden by the command line.

use crate::accel::{Backend, BuildQuality};
pub use crate::geom::offset::AcneMethod;
use crate::memory::Limits;
pub use crate::shading::fresnel::FresnelModel;

/// How to render.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel: n×n stratified sub-pixel samples, so a square (1, 4, 9, 16…);
    /// other values are rounded up to the next square.
    pub spp: u32,
    /// Deepest recursion of reflected and refracted rays (0: camera rays only).
    pub max_depth: u32,
    /// Intersection backend (`None`: the build's default).
    pub accel: Option<Backend>,
    /// Build quality: Embree's, and `High` gives our BVH spatial splits too.
    pub quality: BuildQuality,
    /// Fresnel equations for dielectrics.
    pub fresnel: FresnelModel,
    /// How secondary rays avoid re-hitting their own surface.
    pub acne: AcneMethod,
    /// Spectral or RGB transport.
    pub spectral: SpectralMode,
    /// Branches whose throughput falls below this (max over channels) are not traced.
    pub throughput_cutoff: f32,
    /// Shadow rays pass dielectrics, weighted by their Fresnel transmittance (no
    /// refraction of the shadow ray); off by default: dielectrics cast shadows (Whitted).
    pub transmissive_shadows: bool,
    /// Render threads (0: one per core).
    pub threads: usize,
    /// Most bytes the render may take (`None`: 80% of what the machine allows); see
    /// [`crate::scene::budget`].
    pub memory_limit: Option<u64>,
    /// Most bytes one decoded texture may take, and with it all of them together
    /// (`None`: 2 GiB per texture); see [`crate::scene::budget`].
    pub texture_budget: Option<u64>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            spp: 4,
            max_depth: 8,
            accel: None,
            quality: BuildQuality::Medium,
            fresnel: FresnelModel::Exact,
            acne: AcneMethod::Robust,
            spectral: SpectralMode::Auto,
            throughput_cutoff: 1e-3,
            transmissive_shadows: false,
            threads: 0,
            memory_limit: None,
            texture_budget: None,
        }
    }
}

/// RGB or spectral transport.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpectralMode {
    /// Spectral only when a material is dispersive.
    #[default]
    Auto,
    /// Always RGB.
    Rgb,
    /// Always spectral, with this many wavelengths per sample.
    Wavelengths(u32),
}

impl RenderSettings {
    /// The memory limits these settings give on this machine ([`Limits::new`]).
    #[must_use]
    pub fn limits(&self) -> Limits {
        Limits::new(self.memory_limit, self.texture_budget)
    }
}
