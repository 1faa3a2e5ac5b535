//! Lights, and what each delivers to a point: the direction to it, its distance, and
//! the irradiance it gives a surface facing it (normal incidence).
//!
//! Units follow the project's conventions: a point light's intensity is radiant
//! intensity I (W/sr), so at distance d it gives E⊥ = I/d² and a surface at angle θ
//! receives E = I·cosθ/d²; a directional light gives irradiance E⊥ (W/m²) at normal
//! incidence.

use glam::Vec3;

use super::area_light::AreaLight;
use super::cie::Blackbody;
use crate::color::Rgb;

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
    /// A quad, disk or sphere of uniform radiance ([`AreaLight`]), sampled with
    /// [`AreaLight::samples`] shadow rays per shading point.
    Area(AreaLight),
}

impl Light {
    /// The light's spectral shape.
    #[must_use]
    pub fn illuminant(&self) -> Illuminant {
        match *self {
            Light::Point { illuminant, .. }
            | Light::Spot { illuminant, .. }
            | Light::Directional { illuminant, .. } => illuminant,
            Light::Area(ref a) => a.illuminant,
        }
    }

    /// The area light this is, if it is one.
    #[inline]
    #[must_use]
    pub fn as_area(&self) -> Option<&AreaLight> {
        if let Light::Area(a) = self { Some(a) } else { None }
    }
}

/// Light arriving at a point from one light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the point toward the light, ωᵢ.
    pub wi: Vec3,
    /// The light's position (`None` for lights at infinity).
    pub position: Option<Vec3>,
    /// Irradiance on a surface facing the light, E⊥ (W/m²); multiply by cosθ.
    pub irradiance: Rgb,
}

/// A light's colour as the renderer uses it, prepared once per render: the tint RGB
/// transport multiplies its intensity by ((1, 1, 1) for D65, a blackbody's linear
/// sRGB) and, for a blackbody, the spectrum spectral transport uses instead of D65.
#[derive(Clone, Debug, PartialEq)]
pub struct LightColor {
    /// Multiplies the light's RGB intensity in RGB transport.
    pub tint: Rgb,
    /// The light's normalised spectrum, when it is not D65.
    pub blackbody: Option<Blackbody>,
}

impl LightColor {
    /// The colour of a light with spectral shape `illuminant`.
    #[must_use]
    pub fn new(illuminant: Illuminant) -> Self {
        match illuminant {
            Illuminant::D65 => LightColor { tint: Rgb::ONE, blackbody: None },
            Illuminant::Blackbody(kelvin) => {
                let b = Blackbody::new(kelvin);
                LightColor { tint: b.rgb, blackbody: Some(b) }
            }
        }
    }
}

/// Hermite smoothstep: 0 at x ≤ a, 1 at x ≥ b, t²(3 − 2t) with t = (x − a)/(b − a)
/// between; a hard step at `b` when a ≥ b.
#[inline]
#[must_use]
pub fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    if a >= b {
        return if x >= b { 1.0 } else { 0.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Light {
    /// The light's contribution at `p`, or `None` when it gives nothing there (outside
    /// a spot's outer cone, beyond `range`, zero intensity, or at the light's position).
    ///
    /// * Point: ωᵢ = (x_L − p)/d, E⊥ = I/d².
    /// * Spot: as a point light times the cone falloff
    ///   smoothstep(cos θ_outer, cos θ_inner, cos θ), θ the angle between the spot's
    ///   axis and the direction from the light to `p` (pbrt-v4 `SpotLight`, §12.1.2).
    /// * Directional: ωᵢ = −direction, E⊥ = E.
    /// * Area: `None`; an area light gives many directions ([`AreaLight`]'s shape
    ///   samples them).
    #[inline(always)]
    #[must_use]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        let point = |position: Vec3, intensity: Rgb, range: Option<f32>| -> Option<(Vec3, f32, Rgb)> {
            let to = position - p;
            let d2 = to.length_squared();
            let d = d2.sqrt();
            if d.is_nan() || d <= 0.0 || range.is_some_and(|r| d > r) || intensity == Rgb::ZERO {
                return None;
            }
            Some((to / d, d, intensity / d2))
        };
        match *self {
            Light::Point { position, intensity, range, .. } => {
                let (wi, _, e) = point(position, intensity, range)?;
                Some(LightSample { wi, position: Some(position), irradiance: e })
            }
            Light::Spot { position, direction, intensity, inner_cone, outer_cone, range, .. } => {
                let (wi, _, e) = point(position, intensity, range)?;
                let cos_theta = (-wi).dot(direction.normalize_or_zero());
                let falloff = smoothstep(outer_cone.cos(), inner_cone.cos(), cos_theta);
                (falloff > 0.0).then(|| LightSample { wi, position: Some(position), irradiance: falloff * e })
            }
            Light::Directional { direction, irradiance, .. } => {
                let wi = -direction.normalize_or_zero();
                (wi != Vec3::ZERO && irradiance != Rgb::ZERO).then_some(LightSample { wi, position: None, irradiance })
            }
            Light::Area(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_falls_off_with_the_square_of_distance() {
        let light = Light::Point {
            position: Vec3::new(0.0, 4.0, 0.0),
            intensity: Rgb::splat(8.0),
            range: None,
            illuminant: Illuminant::D65,
        };
        let s = light.sample(Vec3::ZERO).unwrap();
        assert_eq!(s.wi, Vec3::Y);
        assert_eq!(s.irradiance, Rgb::splat(0.5));
        assert_eq!(s.position, Some(Vec3::new(0.0, 4.0, 0.0)));
        let ranged = Light::Point {
            position: Vec3::new(0.0, 4.0, 0.0),
            intensity: Rgb::ONE,
            range: Some(3.0),
            illuminant: Illuminant::D65,
        };
        assert!(ranged.sample(Vec3::ZERO).is_none());
        assert!(light.sample(Vec3::new(0.0, 4.0, 0.0)).is_none());
    }

    #[test]
    fn spot_is_full_inside_the_inner_cone_and_dark_outside_the_outer() {
        let spot = Light::Spot {
            position: Vec3::new(0.0, 2.0, 0.0),
            direction: -Vec3::Y,
            intensity: Rgb::splat(4.0),
            inner_cone: 20f32.to_radians(),
            outer_cone: 30f32.to_radians(),
            range: None,
            illuminant: Illuminant::D65,
        };
        assert_eq!(spot.sample(Vec3::ZERO).unwrap().irradiance, Rgb::ONE);
        let at = |deg: f32| spot.sample(Vec3::new(2.0 * deg.to_radians().tan(), 0.0, 0.0));
        // Inside the inner cone: exactly I/d² (falloff 1).
        let d = 2.0 / 19f32.to_radians().cos();
        assert!((at(19.0).unwrap().irradiance.x * d * d - 4.0).abs() < 1e-5);
        assert!(at(31.0).is_none());
        let mid = at(25.0).unwrap().irradiance.x * (2.0 / 25f32.to_radians().cos()).powi(2) / 4.0;
        assert!(mid > 0.05 && mid < 0.95, "smooth falloff between the cones: {mid}");
    }

    #[test]
    fn directional_light_gives_its_irradiance_everywhere() {
        let sun = Light::Directional {
            direction: Vec3::new(0.0, -2.0, 0.0),
            irradiance: Rgb::new(1.0, 2.0, 3.0),
            illuminant: Illuminant::D65,
        };
        let s = sun.sample(Vec3::new(100.0, -5.0, 3.0)).unwrap();
        assert_eq!((s.wi, s.position, s.irradiance), (Vec3::Y, None, Rgb::new(1.0, 2.0, 3.0)));
    }

    #[test]
    fn smoothstep_ends_exactly() {
        assert_eq!(smoothstep(0.5, 0.9, 0.9), 1.0);
        assert_eq!(smoothstep(0.5, 0.9, 0.5), 0.0);
        assert_eq!(smoothstep(0.5, 0.9, 0.7), 0.5);
        assert_eq!(smoothstep(0.9, 0.9, 0.9), 1.0);
    }
}
