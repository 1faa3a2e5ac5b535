//! `[environment]`: what rays that leave the scene see.
//!
//! ```toml
//! [environment]
//! file = "sky.hdr"     # an equirectangular radiance image (.hdr, .exr; PNG/JPEG read as linear)
//! # color = [0.8, 0.9, 1.0]   # or a constant radiance (one number or [r, g, b])
//! intensity = 1        # multiplies the radiance
//! rotation = 0         # degrees about +Y
//! light = false        # true: it also lights surfaces that reflect light (sampled)
//! samples = 16         # directions per shading point when it does
//! ```
//!
//! The mapping is [`crate::shading::environment`]'s: +Y up, the image's centre column
//! facing −Z.

use serde::Deserialize;
use toml::Spanned;

use super::Builder;
use crate::Result;
use crate::shading::area_light::MAX_LIGHT_SAMPLES;
use crate::shading::environment::{Environment, EnvironmentSource};
use crate::shading::environment_light::DEFAULT_ENVIRONMENT_SAMPLES;
use crate::shading::material::params::Triple;

/// `[environment]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EnvironmentDef {
    color: Option<Spanned<Triple>>,
    file: Option<Spanned<String>>,
    intensity: Option<Spanned<f32>>,
    rotation: Option<Spanned<f32>>,
    light: Option<bool>,
    samples: Option<Spanned<u32>>,
}

impl Builder<'_> {
    /// The environment of `def` (its image resolved against the scene file's folder and
    /// checked to exist; decoded at render set-up).
    pub(super) fn environment(&self, def: &Spanned<EnvironmentDef>) -> Result<Environment> {
        let d = def.get_ref();
        let source = match (&d.color, &d.file) {
            (Some(c), None) => EnvironmentSource::Color(c.get_ref().0),
            (None, Some(f)) => {
                let path = self.resolve(f)?;
                if let Err(e) = crate::files::check_regular(&path) {
                    let problem = crate::scene::load::diag::file_problem(f.get_ref(), &e);
                    return Err(self.err(f.span(), format!("environment: {problem}")));
                }
                EnvironmentSource::Image(path)
            }
            (Some(_), Some(f)) => return Err(self.err(f.span(), "environment: give either `color` or `file`")),
            (None, None) => return Err(self.err(def.span(), "environment: give `color` or `file`")),
        };
        let samples = d.samples.as_ref().map_or(DEFAULT_ENVIRONMENT_SAMPLES, |n| *n.get_ref());
        if let Some(n) = &d.samples {
            if !(1..=MAX_LIGHT_SAMPLES).contains(n.get_ref()) {
                return Err(
                    self.err(n.span(), format!("environment: samples {}: give 1 to {MAX_LIGHT_SAMPLES}", n.get_ref()))
                );
            }
            if d.light != Some(true) {
                return Err(self.err(n.span(), "environment: `samples` counts the directions of `light = true`"));
            }
        }
        let env = Environment {
            source,
            intensity: d.intensity.as_ref().map_or(1.0, |i| *i.get_ref()),
            rotation: d.rotation.as_ref().map_or(0.0, |r| *r.get_ref()),
            light: (d.light == Some(true)).then_some(samples),
        };
        env.check().map_err(|m| {
            let span = if m.starts_with("intensity") {
                d.intensity.as_ref().map(Spanned::span)
            } else if m.starts_with("rotation") {
                d.rotation.as_ref().map(Spanned::span)
            } else {
                d.color.as_ref().map(Spanned::span)
            };
            self.err(span.unwrap_or_else(|| def.span()), format!("environment: {m}"))
        })?;
        Ok(env)
    }
}
