//! The environment: radiance arriving from infinitely far away, which every ray that
//! leaves the scene returns (a sky for glass and metal to reflect and refract). No
//! environment is black.
//!
//! * [`Environment`] is what a scene asks for: a constant colour, or an
//!   equirectangular (latitude–longitude) radiance image (Radiance `.hdr`, OpenEXR,
//!   or PNG/JPEG, read as linear), times `intensity`, turned by `rotation` degrees
//!   about +Y.
//! * [`EnvironmentMap`] is the same decoded for the render, held to the per-texture
//!   budget as textures are, and looked up bilinearly, the ray cone's spread choosing
//!   the mip level as it does for textures.
//!
//! # Mapping
//! +Y is up: the image's top row looks straight up, its bottom row straight down. The
//! centre column faces −Z, where a glTF camera looks by default; the left and right
//! edges face +Z, +X is a quarter of the width right of the centre and −X a quarter
//! left of it (the image as seen from inside the sphere, not mirrored):
//!
//! u = ½ + atan2(x, −z)/(2π), v = arccos(y)/π.
//!
//! Mitsuba 3's `envmap` puts the centre column at +Z: its maps look the same here with
//! `rotation = 180`. `rotation` θ turns the environment counter-clockwise seen from
//! above (a right-handed turn about +Y, which takes +X toward −Z): the radiance in
//! direction d is the map's in direction R_y(−θ)·d.

use std::path::PathBuf;

use glam::{Vec2, Vec3, Vec4};

use super::radiance::Radiance;
use super::texture::decode::{dimensions, pyramid_bytes};
use super::texture::{MipMap, Sampler, Wrap};
use crate::color::Rgb;
use crate::memory::{Bytes, Limits};
use crate::{Error, Result};

/// What a scene's environment is.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// A colour or an image.
    pub source: EnvironmentSource,
    /// Multiplies the radiance (finite, not negative).
    pub intensity: f32,
    /// Degrees about +Y (see the module's documentation).
    pub rotation: f32,
    /// Lights the surfaces that reflect light (`[environment] light = true`), with
    /// this many directions per shading point ([`crate::shading::environment_light`]);
    /// `None`: only seen by the rays that leave the scene.
    pub light: Option<u32>,
}

/// Where an environment's radiance comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvironmentSource {
    /// The same radiance (W·sr⁻¹·m⁻²) in every direction.
    Color(Rgb),
    /// An equirectangular radiance image.
    Image(PathBuf),
}

impl Environment {
    /// A constant environment of radiance `c`.
    #[must_use]
    pub fn color(c: Rgb) -> Self {
        Environment { source: EnvironmentSource::Color(c), intensity: 1.0, rotation: 0.0, light: None }
    }

    /// Checks that the colour and intensity are finite and not negative and the
    /// rotation finite: `Err` names the value at fault.
    ///
    /// # Errors
    /// The message, for the caller to place.
    pub fn check(&self) -> std::result::Result<(), String> {
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(format!("intensity {} must be finite and not negative", self.intensity));
        }
        if !self.rotation.is_finite() {
            return Err(format!("rotation {} must be finite", self.rotation));
        }
        if let EnvironmentSource::Color(c) = self.source
            && !(c.is_finite() && c.min_element() >= 0.0)
        {
            return Err(format!("color {c} must be finite and not negative"));
        }
        Ok(())
    }
}

/// The direction `d` (unit) as equirectangular image coordinates, unrotated: the
/// module's mapping, u in [0, 1) wrapping, v in [0, 1] from the top.
#[must_use]
pub fn equirect_uv(d: Vec3) -> Vec2 {
    let u = 0.5 + d.x.atan2(-d.z) * (0.5 / std::f32::consts::PI);
    let v = d.y.clamp(-1.0, 1.0).acos() * std::f32::consts::FRAC_1_PI;
    Vec2::new(u, v)
}

/// The unit direction of the equirectangular image coordinates `uv`, unrotated: the
/// inverse of [`equirect_uv`].
#[must_use]
pub fn equirect_direction(uv: Vec2) -> Vec3 {
    let (phi, theta) = ((uv.x - 0.5) * std::f32::consts::TAU, uv.y * std::f32::consts::PI);
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// An environment ready to render.
#[derive(Clone, Debug)]
pub struct EnvironmentMap {
    source: Decoded,
    intensity: f32,
    /// sin and cos of the rotation.
    turn: (f32, f32),
}

#[derive(Clone, Debug)]
enum Decoded {
    Color(Rgb),
    Image(MipMap),
}

/// Equirectangular maps wrap in u (around the horizon) and clamp in v (at the poles).
const SAMPLER: Sampler = Sampler { wrap: [Wrap::Repeat, Wrap::ClampToEdge], nearest: false };

impl EnvironmentMap {
    /// `env` decoded, its image held to `limits.per_texture`.
    ///
    /// # Errors
    /// [`Error::Load`] naming the image that cannot be read or decoded, is over budget,
    /// or holds a texel that is negative or not finite; [`Error::Invalid`] for a bad
    /// colour, intensity or rotation.
    pub fn load(env: &Environment, limits: &Limits) -> Result<Self> {
        env.check().map_err(|m| Error::Invalid(format!("environment: {m}")))?;
        let source = match &env.source {
            EnvironmentSource::Color(c) => Decoded::Color(*c),
            EnvironmentSource::Image(path) => Decoded::Image(decode(path, limits)?),
        };
        let (sin, cos) = env.rotation.to_radians().sin_cos();
        Ok(EnvironmentMap { source, intensity: env.intensity, turn: (sin, cos) })
    }

    /// The decoded image (`None` for a constant colour).
    #[must_use]
    pub fn image(&self) -> Option<&MipMap> {
        match &self.source {
            Decoded::Image(m) => Some(m),
            Decoded::Color(_) => None,
        }
    }

    /// sin and cos of the rotation.
    #[must_use]
    pub fn turn(&self) -> (f32, f32) {
        self.turn
    }

    /// [`Self::radiance`] in the transport `R` at the wavelengths `wl` (upsampled as
    /// emission is), `None` where it is black.
    #[inline]
    #[must_use]
    pub fn seen<R: Radiance>(&self, d: Vec3, spread: f32, wl: &R::Wavelengths) -> Option<R> {
        R::emitted(self.radiance(d, spread), wl)
    }

    /// The radiance arriving along −`d` (seen looking in the unit direction `d`), for a
    /// ray cone spreading `spread` radians.
    #[must_use]
    pub fn radiance(&self, d: Vec3, spread: f32) -> Rgb {
        match &self.source {
            Decoded::Color(c) => *c * self.intensity,
            Decoded::Image(m) => {
                // R_y(−θ)·d.
                let (s, c) = self.turn;
                let d = Vec3::new(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
                // A cone of `spread` radians covers spread/(2π) of the width.
                let width = spread.abs() * (0.5 / std::f32::consts::PI);
                m.sample(equirect_uv(d), width, SAMPLER).truncate() * self.intensity
            }
        }
    }
}

/// The bytes `env`'s image will take decoded, from its header (0 for a colour), and
/// its sampling distribution when it is a light, the image checked against the
/// per-texture budget: what the render's memory estimate adds.
///
/// # Errors
/// As [`EnvironmentMap::load`], for the header.
pub fn planned_bytes(env: &Environment, limits: &Limits) -> Result<u64> {
    match &env.source {
        EnvironmentSource::Color(_) => Ok(0),
        EnvironmentSource::Image(path) => {
            let (w, h, bytes) = plan(path, &read(path)?, limits)?;
            let light = env.light.map_or(0, |_| super::environment_light::planned_bytes(w, h));
            Ok(bytes + light)
        }
    }
}

fn read(path: &std::path::Path) -> Result<Vec<u8>> {
    crate::files::read(path).map_err(|e| Error::load(path, format!("environment: cannot read the image: {e}")))
}

/// The image's size from its header and the bytes it takes decoded, within the
/// per-texture budget.
fn plan(path: &std::path::Path, bytes: &[u8], limits: &Limits) -> Result<(u32, u32, u64)> {
    let err = |m: String| Error::load(path, format!("environment: {m}"));
    let (w, h) = dimensions(bytes).map_err(|e| err(format!("cannot decode the image: {e}")))?;
    let need = pyramid_bytes(w, h);
    if need > limits.per_texture {
        return Err(err(format!(
            "the image {w}×{h} needs {} as linear float with its mip maps, over the per-texture budget of {} \
             (raise it with --texture-budget or [render] texture_budget)",
            Bytes(need),
            Bytes(limits.per_texture)
        )));
    }
    Ok((w, h, need))
}

/// Decodes the image at `path`, within the per-texture budget, and checks its texels.
fn decode(path: &std::path::Path, limits: &Limits) -> Result<MipMap> {
    let err = |m: String| Error::load(path, format!("environment: {m}"));
    let bytes = read(path)?;
    let (w, h, _) = plan(path, &bytes, limits)?;
    let m =
        MipMap::decode(&bytes, false, limits.per_texture).map_err(|e| err(format!("cannot decode the image: {e}")))?;
    for y in 0..h {
        for x in 0..w {
            let t = m.texel(0, x, y).unwrap_or(Vec4::ZERO).truncate();
            if !(t.is_finite() && t.min_element() >= 0.0) {
                return Err(err(format!("texel ({x}, {y}) is {t}: radiance must be finite and not negative")));
            }
        }
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mapping_puts_minus_z_at_the_centre_and_plus_x_to_its_right() {
        let uv = |d: Vec3| equirect_uv(d.normalize());
        assert_eq!(uv(Vec3::NEG_Z), Vec2::new(0.5, 0.5));
        assert_eq!(uv(Vec3::X), Vec2::new(0.75, 0.5));
        assert_eq!(uv(Vec3::NEG_X), Vec2::new(0.25, 0.5));
        assert_eq!(uv(Vec3::Z).x.rem_euclid(1.0), 0.0, "the seam faces +Z");
        assert_eq!(uv(Vec3::Y).y, 0.0);
        assert_eq!(uv(Vec3::NEG_Y).y, 1.0);
        for d in [Vec3::new(0.3, 0.5, -0.8), Vec3::new(-0.9, -0.2, 0.1), Vec3::new(0.1, 0.9, 0.4)] {
            let d = d.normalize();
            assert!((equirect_direction(equirect_uv(d)) - d).length() < 1e-6, "{d} round trips");
        }
    }
}
