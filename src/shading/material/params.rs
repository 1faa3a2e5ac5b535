//! Materials' parameters as scene files write them: each model reads its own table in
//! its own file (`XDef` and `from_params`), as Mitsuba's plugins parse their own
//! parameters; this module holds what they share, and [`Params`], what they need from
//! the file they are read from (the TOML loader implements it).
//!
//! Colours and scales are one number or `[r, g, b]` ([`Triple`]); a texture is an
//! image `file` or a procedural `pattern` ([`TextureDef`]); every colour must be finite
//! and not negative. Errors name the material, the key and the place in the file.
//!
//! Every model also takes `emission` (radiance, default black), `light = true` (the
//! emission lights other surfaces as a mesh light; without it, it only glows), and,
//! where the model has a shading normal, `normal_map` and `bump`.

use std::fmt;
use std::ops::Range;

use glam::Vec3;
use serde::Deserialize;
use serde::de::{self, SeqAccess, Visitor};
use toml::Spanned;

use super::{Material, Model};
use crate::color::Rgb;
use crate::shading::texture::{Bump, NormalMap, TextureRef};
use crate::shading::thin_film::ThinFilm;
use crate::{Error, Result};

/// A colour or scale: one number for all three channels, or `[r, g, b]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triple(pub Vec3);

impl<'de> Deserialize<'de> for Triple {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Triple;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Triple, E> {
                Ok(Triple(Vec3::splat(v as f32)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Triple, E> {
                Ok(Triple(Vec3::splat(v as f32)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Triple, E> {
                Ok(Triple(Vec3::splat(v as f32)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> std::result::Result<Triple, A::Error> {
                let a = <[f32; 3]>::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Triple(Vec3::from(a)))
            }
        }
        d.deserialize_any(V)
    }
}

/// A texture: an image `file`, or a procedural `pattern`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureDef {
    /// An image, relative to the scene file.
    pub file: Option<Spanned<String>>,
    /// checker | noise | fbm | turbulence | marble | wood.
    pub pattern: Option<Spanned<String>>,
    /// The two colours a pattern mixes.
    pub colors: Option<[Triple; 2]>,
    /// A pattern's frequency; an image's UV scale.
    pub scale: Option<Spanned<f32>>,
    /// Octaves of fbm, turbulence and marble (1 to 16).
    pub octaves: Option<Spanned<u32>>,
    /// How far marble's veins or wood's rings are pushed around.
    pub strength: Option<Spanned<f32>>,
    /// "uv" or "object".
    pub space: Option<Spanned<String>>,
    /// "repeat", "clamp" or "mirror".
    pub wrap: Option<Spanned<String>>,
    /// "linear" or "nearest".
    pub filter: Option<Spanned<String>>,
    /// Bump maps: scene units per unit of height.
    pub height: Option<Spanned<f32>>,
}

/// A thin film on a dielectric or a conductor: `iridescence = { thickness = 400,
/// ior = 1.3, factor = 1 }`, as glTF's `KHR_materials_iridescence` gives it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmDef {
    /// Thickness in nm (default 400); with `thickness_texture`, where it reads 1.
    pub thickness: Option<Spanned<f32>>,
    /// Thickness in nm where `thickness_texture` reads 0 (default 100).
    pub thickness_min: Option<Spanned<f32>>,
    /// The film's index of refraction (default 1.3).
    pub ior: Option<Spanned<f32>>,
    /// Strength in [0, 1] (default 1).
    pub factor: Option<Spanned<f32>>,
    /// Thickness from `thickness_min` to `thickness` by its green channel (a pattern's
    /// value).
    pub thickness_texture: Option<Spanned<TextureDef>>,
    /// Multiplies `factor` by its red channel (a pattern's value).
    pub factor_texture: Option<Spanned<TextureDef>>,
}

/// What every material may have besides its model: emission, a normal map, a bump map.
#[derive(Debug, Default)]
pub struct Surface {
    /// Emitted radiance (default black).
    pub emission: Option<Triple>,
    /// Whether the emission lights other surfaces (default: it only glows).
    pub light: Option<Spanned<bool>>,
    /// A tangent-space normal map.
    pub normal_map: Option<Spanned<TextureDef>>,
    /// A height map.
    pub bump: Option<Spanned<TextureDef>>,
}

/// What a material's parameters need from the file they are read from.
pub trait Params<'i> {
    /// The material's table, without its `type`, as `T` (once).
    ///
    /// # Errors
    /// The deserializer's error at its place.
    fn parse<T: Deserialize<'i>>(&mut self) -> Result<T>;
    /// The material's name.
    fn name(&self) -> &str;
    /// An error at `span` of the file (the material's table when `None`).
    fn error(&self, span: Option<Range<usize>>, message: String) -> Error;
    /// The texture `def`, its file resolved against the scene file's folder; `srgb` for
    /// colour data; messages start with `what`.
    ///
    /// # Errors
    /// A bad key, a missing or unreadable file.
    fn texture(&self, def: &Spanned<TextureDef>, srgb: bool, what: &str) -> Result<TextureRef>;

    /// "material `NAME`: field", how messages start.
    fn what(&self, field: &str) -> String {
        format!("material `{}`: {field}", self.name())
    }

    /// A colour or scale (`default` when absent): finite and not negative.
    ///
    /// # Errors
    /// A message naming `field`.
    fn color(&self, v: Option<Triple>, default: Rgb, field: &str) -> Result<Rgb> {
        let v = v.map_or(default, |t| t.0);
        if !v.is_finite() || v.min_element() < 0.0 {
            return Err(self.error(None, format!("{} must be finite and not negative", self.what(field))));
        }
        Ok(v)
    }

    /// A positive number (`default` when absent).
    ///
    /// # Errors
    /// A message naming `field`, at its place.
    fn positive(&self, v: Option<&Spanned<f32>>, default: f32, field: &str) -> Result<f32> {
        let x = v.map_or(default, |v| *v.get_ref());
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.error(v.map(Spanned::span), format!("{} must be positive", self.what(field))))
        }
    }

    /// The film of `def`, `None` when it changes nothing (no strength or no thickness).
    ///
    /// # Errors
    /// Thicknesses that are negative or not finite, an index below 1, a strength
    /// outside [0, 1], textures that cannot be found, at their place.
    fn film(&self, def: &Spanned<FilmDef>) -> Result<Option<ThinFilm>> {
        let d = def.get_ref();
        let what = self.what("iridescence");
        let number = |v: &Option<Spanned<f32>>, default: f32, key: &str, ok: &dyn Fn(f32) -> bool, rule: &str| {
            let x = v.as_ref().map_or(default, |v| *v.get_ref());
            if x.is_finite() && ok(x) {
                Ok(x)
            } else {
                let span = v.as_ref().map_or_else(|| def.span(), Spanned::span);
                Err(self.error(Some(span), format!("{what}: {key} = {x} {rule}")))
            }
        };
        let film = ThinFilm {
            thickness: number(&d.thickness, 400.0, "thickness", &|x| x >= 0.0, "must be a thickness in nm, 0 or more")?,
            thickness_min: number(&d.thickness_min, 100.0, "thickness_min", &|x| x >= 0.0, "must be 0 or more")?,
            ior: number(&d.ior, 1.3, "ior", &|x| x >= 1.0, "must be at least 1")?,
            factor: number(&d.factor, 1.0, "factor", &|x| (0.0..=1.0).contains(&x), "must be in [0, 1]")?,
            thickness_texture: match &d.thickness_texture {
                Some(t) => Some(self.texture(t, false, &format!("{what}: thickness_texture"))?),
                None => None,
            },
            factor_texture: match &d.factor_texture {
                Some(t) => Some(self.texture(t, false, &format!("{what}: factor_texture"))?),
                None => None,
            },
        };
        Ok((!film.is_inert()).then_some(film))
    }

    /// An error when a model without a Fresnel interface is given a thin film.
    ///
    /// # Errors
    /// A message naming `iridescence`, at its place.
    fn no_film(&self, f: &Option<Spanned<de::IgnoredAny>>) -> Result<()> {
        match f {
            Some(f) => Err(self.error(
                Some(f.span()),
                format!(
                    "{}: only dielectric and conductor materials take a thin film (it lies on a Fresnel \
                     interface)",
                    self.what("iridescence")
                ),
            )),
            None => Ok(()),
        }
    }

    /// An error when a model that takes no colour texture is given one.
    ///
    /// # Errors
    /// A message naming `texture`, at its place.
    fn no_texture(&self, t: &Option<Spanned<de::IgnoredAny>>) -> Result<()> {
        match t {
            Some(t) => Err(self.error(
                Some(t.span()),
                format!("{}: only phong materials take a colour texture", self.what("texture")),
            )),
            None => Ok(()),
        }
    }
}

/// The models a scene file's `type` may name.
pub const MODEL_TYPES: &[&str] = &["phong", "mirror", "dielectric", "conductor"];

impl Material {
    /// The material of `type = kind` read from `p`'s table: each model reads its own
    /// keys, then what every material may have.
    ///
    /// # Errors
    /// Unknown keys, bad values, textures that cannot be found, at their place.
    pub fn from_params<'i>(kind: &str, p: &mut impl Params<'i>) -> Result<Material> {
        let (model, surface): (Model, Surface) = match kind {
            "phong" => super::phong::from_params(p.parse()?, p)?,
            "mirror" => super::mirror::from_params(p.parse()?, p)?,
            "dielectric" => super::dielectric::from_params(p.parse()?, p)?,
            "conductor" => super::conductor::from_params(p.parse()?, p)?,
            _ => return Err(p.error(None, format!("{}: `{kind}` is not a material type", p.what("type")))),
        };
        let normal_map = match &surface.normal_map {
            Some(t) => Some(NormalMap { texture: p.texture(t, false, &p.what("normal_map"))?, scale: 1.0 }),
            None => None,
        };
        let bump = match &surface.bump {
            Some(def) => {
                let height = def.get_ref().height.as_ref();
                let scale = height.map_or(0.01, |h| *h.get_ref());
                if !scale.is_finite() {
                    return Err(
                        p.error(height.map(Spanned::span), format!("{}: height must be finite", p.what("bump")))
                    );
                }
                Some(Bump { texture: p.texture(def, false, &p.what("bump"))?, scale })
            }
            None => None,
        };
        let emission = p.color(surface.emission, Rgb::ZERO, "emission")?;
        let light = surface.light.as_ref().is_some_and(|l| *l.get_ref());
        if light && emission == Rgb::ZERO {
            let span = surface.light.as_ref().map(Spanned::span);
            return Err(p.error(span, format!("{}: a light needs an emission", p.what("light"))));
        }
        Ok(Material { name: p.name().to_string(), model, emission, light, normal_map, bump, ..Material::default() })
    }
}
