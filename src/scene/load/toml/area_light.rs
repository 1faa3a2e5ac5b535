//! `[[light]]` of type `quad`, `disk` and `sphere`: area lights.
//!
//! ```toml
//! [[light]]
//! type = "quad"
//! corner = [-0.5, 3, -0.5]
//! edges = [[1, 0, 0], [0, 0, 1]]   # emits toward edges[0] × edges[1] (here -y)
//! radiance = 10                    # W/(sr·m²): one number or [r, g, b]
//! samples = 4                      # shadow rays per shading point
//!
//! [[light]]
//! type = "disk"
//! center = [0, 3, 0]
//! normal = [0, -1, 0]              # the side it emits from
//! radius = 0.5
//! power = 100                      # W (instead of radiance), with an optional color
//!
//! [[light]]
//! type = "sphere"
//! center = [2, 1, 0]
//! radius = 0.2
//! power = 50
//! temperature = 2700               # kelvin: a blackbody instead of D65
//! ```
//!
//! `power` Φ gives the radiance L = color·Φ/(π·A), A the emitting area
//! ([`AreaLight::radiance_for_power`]).

use std::ops::Range;

use glam::Vec3;
use serde::Deserialize;

use super::Builder;
use super::defs::Tagged;
use crate::Result;
use crate::color::Rgb;
use crate::shading::area_light::{AreaLight, AreaShape, DEFAULT_LIGHT_SAMPLES, MAX_LIGHT_SAMPLES};
use crate::shading::light::Illuminant;
use crate::shading::material::params::Triple;

/// What every area light says about its emission.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct QuadDef {
    corner: [f64; 3],
    edges: [[f32; 3]; 2],
    radiance: Option<Triple>,
    power: Option<f32>,
    color: Option<Triple>,
    temperature: Option<f32>,
    samples: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DiskDef {
    center: [f64; 3],
    normal: [f32; 3],
    radius: f32,
    radiance: Option<Triple>,
    power: Option<f32>,
    color: Option<Triple>,
    temperature: Option<f32>,
    samples: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SphereDef {
    center: [f64; 3],
    radius: f32,
    radiance: Option<Triple>,
    power: Option<f32>,
    color: Option<Triple>,
    temperature: Option<f32>,
    samples: Option<u32>,
}

/// The emission of an area light as written.
struct Emission {
    radiance: Option<Triple>,
    power: Option<f32>,
    color: Option<Triple>,
    samples: Option<u32>,
}

impl Builder<'_> {
    /// The area light of a `[[light]]` of type `quad`, `disk` or `sphere`, and its
    /// temperature (the caller turns it into the illuminant).
    pub(super) fn area_light(
        &self,
        tagged: Tagged<'_>,
        illuminant: impl Fn(Option<f32>) -> Result<Illuminant>,
    ) -> Result<AreaLight> {
        let span = tagged.span.clone();
        let kind = tagged.kind.clone();
        let (shape, emission, temperature) = match kind.as_str() {
            "quad" => {
                let d: QuadDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let shape = AreaShape::Quad {
                    corner: self.at(d.corner),
                    edge0: Vec3::from(d.edges[0]),
                    edge1: Vec3::from(d.edges[1]),
                };
                (
                    shape,
                    Emission { radiance: d.radiance, power: d.power, color: d.color, samples: d.samples },
                    d.temperature,
                )
            }
            "disk" => {
                let d: DiskDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let normal = Vec3::from(d.normal).normalize_or_zero();
                let shape = AreaShape::Disk { center: self.at(d.center), normal, radius: d.radius };
                (
                    shape,
                    Emission { radiance: d.radiance, power: d.power, color: d.color, samples: d.samples },
                    d.temperature,
                )
            }
            _ => {
                let d: SphereDef = tagged.parse().map_err(|e| self.toml_error(e))?;
                let shape = AreaShape::Sphere { center: self.at(d.center), radius: d.radius };
                (
                    shape,
                    Emission { radiance: d.radiance, power: d.power, color: d.color, samples: d.samples },
                    d.temperature,
                )
            }
        };
        if !shape.is_valid() {
            let why = match kind.as_str() {
                "quad" => "the corner and edges must be finite, the edges neither zero nor parallel",
                "disk" => "the centre must be finite, the normal not zero, the radius positive",
                _ => "the centre must be finite, the radius positive",
            };
            return Err(self.err(span, format!("{kind} light: {why}")));
        }
        let radiance = self.emitted(&shape, &emission, &kind, span.clone())?;
        let samples = emission.samples.unwrap_or(DEFAULT_LIGHT_SAMPLES);
        if !(1..=MAX_LIGHT_SAMPLES).contains(&samples) {
            return Err(self.err(span, format!("{kind} light: samples {samples}: give 1 to {MAX_LIGHT_SAMPLES}")));
        }
        Ok(AreaLight { shape, radiance, samples, illuminant: illuminant(temperature)? })
    }

    /// The radiance `e` asks for: `radiance`, or `power` over the shape's area, either
    /// times `color`.
    fn emitted(&self, shape: &AreaShape, e: &Emission, kind: &str, span: Range<usize>) -> Result<Rgb> {
        let color = self.color(e.color, Vec3::ONE, span.clone(), "light color")?;
        let radiance = match (&e.radiance, e.power) {
            (Some(r), None) => color * r.0,
            (None, Some(watts)) => AreaLight::radiance_for_power(shape, color, watts),
            (Some(_), Some(_)) => {
                return Err(self.err(span, format!("{kind} light: give `radiance` or `power`, not both")));
            }
            (None, None) => {
                return Err(self.err(span, format!("{kind} light: give `radiance` (W/(sr·m²)) or `power` (W)")));
            }
        };
        if !radiance.is_finite() || radiance.min_element() < 0.0 {
            return Err(self.err(span, format!("{kind} light: radiance and power must be finite and not negative")));
        }
        Ok(radiance)
    }
}
