//! `KHR_lights_punctual` lights (the units are in the [`gltf`](crate::scene::load::gltf) module's
//! documentation).
//!
//! A light whose values cannot be rendered as the file means them is dropped with a
//! warning saying why: a node transform that puts it at a non-finite position or
//! collapses its direction, a negative or non-finite intensity or colour, spot cone
//! angles outside the ranges the extension sets, or an unknown type.

use glam::{Mat4, Vec3};
use serde::Deserialize;

use super::doc::{Doc, extension};
use crate::shading::light::{Illuminant, Light};
use crate::{Error, Result};

/// Slack above π/2 accepted (and clamped) for `outerConeAngle`: exporters round π/2.
const OUTER_CONE_SLACK: f32 = 1e-3;

fn default_intensity() -> f32 {
    1.0
}
fn default_color() -> [f32; 3] {
    [1.0; 3]
}
fn default_outer() -> f32 {
    std::f32::consts::FRAC_PI_4
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Spot {
    #[serde(default)]
    inner_cone_angle: f32,
    #[serde(default = "default_outer")]
    outer_cone_angle: f32,
}

/// A `KHR_lights_punctual` light definition.
#[derive(Deserialize)]
pub(crate) struct LightDef {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default = "default_color")]
    color: [f32; 3],
    #[serde(default = "default_intensity")]
    intensity: f32,
    range: Option<f32>,
    spot: Option<Spot>,
}

impl LightDef {
    /// The light placed by `world` (shining down −Z), or why it cannot be.
    pub(crate) fn to_light(&self, world: Mat4) -> std::result::Result<Light, String> {
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(-Vec3::Z).normalize_or_zero();
        if !position.is_finite() {
            return Err("its node transform puts it at a non-finite position".into());
        }
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(format!("intensity {} is negative or not finite", self.intensity));
        }
        let color = Vec3::from(self.color);
        if !(color.is_finite() && color.min_element() >= 0.0) {
            return Err(format!("color {:?} has a negative or non-finite component", self.color));
        }
        let power = color * self.intensity;
        if !power.is_finite() {
            return Err("color × intensity overflows".into());
        }
        let range = self.range.filter(|r| r.is_finite() && *r > 0.0);
        let aimed = || {
            if direction == Vec3::ZERO {
                Err("its node transform collapses its direction (−Z maps to zero or a non-finite vector)".to_string())
            } else {
                Ok(direction)
            }
        };
        match self.kind.as_str() {
            "point" => Ok(Light::Point { position, intensity: power, range, illuminant: Illuminant::D65 }),
            "spot" => {
                let direction = aimed()?;
                let (inner, outer) = self.cone()?;
                Ok(Light::Spot {
                    position,
                    direction,
                    intensity: power,
                    inner_cone: inner,
                    outer_cone: outer,
                    range,
                    illuminant: Illuminant::D65,
                })
            }
            "directional" => {
                Ok(Light::Directional { direction: aimed()?, irradiance: power, illuminant: Illuminant::D65 })
            }
            other => Err(format!("unknown type '{other}' (expected point, spot or directional)")),
        }
    }

    /// The spot cone half-angles: 0 < outer ≤ π/2 and 0 ≤ inner ≤ outer (the
    /// extension asks inner < outer; equal angles, a hard edge, are kept).
    fn cone(&self) -> std::result::Result<(f32, f32), String> {
        use std::f32::consts::FRAC_PI_2;
        let (inner, outer) =
            self.spot.as_ref().map_or((0.0, default_outer()), |s| (s.inner_cone_angle, s.outer_cone_angle));
        if !(outer > 0.0 && outer <= FRAC_PI_2 + OUTER_CONE_SLACK) {
            return Err(format!("outerConeAngle {outer} is outside (0, π/2]"));
        }
        let outer = outer.min(FRAC_PI_2);
        if !(inner >= 0.0 && inner <= outer) {
            return Err(format!("innerConeAngle {inner} is outside [0, outerConeAngle {outer}]"));
        }
        Ok((inner, outer))
    }
}

/// The document's `KHR_lights_punctual` light definitions.
pub(crate) fn punctual_lights(doc: &Doc) -> Result<Vec<LightDef>> {
    let Some(list) = extension(&doc.json, "KHR_lights_punctual").and_then(|e| e.get("lights")) else {
        return Ok(Vec::new());
    };
    let list = list.as_array().ok_or_else(|| Error::load(&doc.path, "KHR_lights_punctual: lights is not an array"))?;
    list.iter()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_value(l.clone())
                .map_err(|e| Error::load(&doc.path, format!("KHR_lights_punctual light {i}: {e}")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn why(light: serde_json::Value, world: Mat4) -> String {
        let def: LightDef = serde_json::from_value(light).unwrap();
        def.to_light(world).unwrap_err()
    }

    #[test]
    fn dropped_lights_say_why() {
        let id = Mat4::IDENTITY;
        assert_eq!(why(json!({ "type": "point", "intensity": -2 }), id), "intensity -2 is negative or not finite");
        assert_eq!(
            why(json!({ "type": "point", "color": [1, -0.5, 1] }), id),
            "color [1.0, -0.5, 1.0] has a negative or non-finite component"
        );
        assert_eq!(
            why(json!({ "type": "point", "color": [1e30, 1, 1], "intensity": 1e30 }), id),
            "color × intensity overflows"
        );
        assert_eq!(
            why(json!({ "type": "spot", "spot": { "outerConeAngle": 2 } }), id),
            "outerConeAngle 2 is outside (0, π/2]"
        );
        assert_eq!(
            why(json!({ "type": "spot", "spot": { "innerConeAngle": 0.5, "outerConeAngle": 0.25 } }), id),
            "innerConeAngle 0.5 is outside [0, outerConeAngle 0.25]"
        );
        assert_eq!(why(json!({ "type": "area" }), id), "unknown type 'area' (expected point, spot or directional)");
        assert_eq!(
            why(json!({ "type": "directional" }), Mat4::from_scale(Vec3::ZERO)),
            "its node transform collapses its direction (−Z maps to zero or a non-finite vector)"
        );
        assert_eq!(
            why(
                json!({ "type": "point" }),
                Mat4::from_translation(Vec3::new(f32::MAX, 0.0, 0.0))
                    * Mat4::from_translation(Vec3::new(f32::MAX, 0.0, 0.0))
            ),
            "its node transform puts it at a non-finite position"
        );
    }

    #[test]
    fn valid_cones_are_kept_and_rounded_pi_2_clamped() {
        let def: LightDef = serde_json::from_value(
            json!({ "type": "spot", "spot": { "innerConeAngle": 0.3, "outerConeAngle": std::f32::consts::FRAC_PI_2 + 5e-4 } }),
        )
        .unwrap();
        match def.to_light(Mat4::IDENTITY).unwrap() {
            Light::Spot { inner_cone, outer_cone, direction, .. } => {
                assert_eq!((inner_cone, outer_cone), (0.3, std::f32::consts::FRAC_PI_2));
                assert_eq!(direction, -Vec3::Z);
            }
            other => panic!("{other:?}"),
        }
    }
}
