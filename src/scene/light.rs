//! Lights. Units follow the project's conventions: a point light's intensity is
//! radiant intensity I (W/sr), so the irradiance it gives at distance d and angle θ is
//! I·cosθ/d²; a directional light gives irradiance E (W/m²) at normal incidence.

use glam::Vec3;

use super::material::Rgb;

/// The spectral shape of a light's emission. Spectral transport multiplies it by the
/// light's colour (upsampled); RGB transport multiplies the colour by its linear sRGB.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Illuminant {
    /// CIE D65, the white of sRGB: a white light is (1, 1, 1) in RGB transport.
    #[default]
    D65,
    /// Planck's law at this temperature (kelvin), normalised to the luminance of the D65
    /// white, so that `intensity` keeps its meaning and only the colour changes.
    Blackbody(f32),
}

/// Temperatures a blackbody light may have (kelvin): outside, a scene has a mistake.
pub const BLACKBODY_KELVIN: std::ops::RangeInclusive<f32> = 500.0..=100_000.0;

/// A light source.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Emits equally in all directions from a point.
    Point {
        /// Position.
        position: Vec3,
        /// Radiant intensity per channel (W/sr).
        intensity: Rgb,
        /// glTF `range`: no light beyond this distance (`None`: unlimited).
        range: Option<f32>,
        /// Spectral shape.
        illuminant: Illuminant,
    },
    /// A point light limited to a cone, with a smooth falloff between the cones.
    Spot {
        /// Position.
        position: Vec3,
        /// Unit vector the cone points along.
        direction: Vec3,
        /// Radiant intensity on the axis (W/sr).
        intensity: Rgb,
        /// Full intensity inside this half-angle (radians).
        inner_cone: f32,
        /// No light outside this half-angle (radians).
        outer_cone: f32,
        /// As for point lights.
        range: Option<f32>,
        /// Spectral shape.
        illuminant: Illuminant,
    },
    /// A light at infinity.
    Directional {
        /// Unit vector the light travels along (from the light into the scene).
        direction: Vec3,
        /// Irradiance at normal incidence (W/m²).
        irradiance: Rgb,
        /// Spectral shape.
        illuminant: Illuminant,
    },
}

impl Light {
    /// The light's spectral shape.
    #[must_use]
    pub fn illuminant(&self) -> Illuminant {
        match *self {
            Light::Point { illuminant, .. }
            | Light::Spot { illuminant, .. }
            | Light::Directional { illuminant, .. } => illuminant,
        }
    }
}
