//! Lights. Units follow the project's conventions: a point light's intensity is
//! radiant intensity I (W/sr), so the irradiance it gives at distance d and angle θ is
//! I·cosθ/d²; a directional light gives irradiance E (W/m²) at normal incidence.

use glam::Vec3;

use super::material::Rgb;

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
    },
    /// A light at infinity.
    Directional {
        /// Unit vector the light travels along (from the light into the scene).
        direction: Vec3,
        /// Irradiance at normal incidence (W/m²).
        irradiance: Rgb,
    },
}
