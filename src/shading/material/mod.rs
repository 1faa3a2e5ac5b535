//! Materials: one of the Whitted models ([`Model`], one file each) plus what every
//! surface may have: emission, a normal map or bump map, and whether it is
//! double-sided.
//!
//! # The interface
//!
//! Every model answers the same questions, over any transport ([`Radiance`]: RGB or
//! a spectrum), and the integrator asks nothing else:
//!
//! * [`Model::scatter`]: the delta lobes a hit sends on through the Whitted tree (none,
//!   one or two), each a direction with its throughput, its media and its kind;
//! * [`Model::eval`]: what it reflects from a light, f_r(ω_o, ω_i) ([`Brdf`]), for
//!   direct lighting; `None` for purely specular models;
//! * [`Model::needs_spectral`]: whether it needs spectral transport (a dispersive
//!   index, a thin film);
//! * [`Model::textured`]: the model with its textures applied at a hit, before it is
//!   asked anything.
//!
//! Adding a model is one file and its line in each `match` here.

pub mod conductor;
pub mod dielectric;
pub mod mirror;
pub mod params;
pub mod phong;

use std::borrow::Cow;

use glam::Vec3;

pub use conductor::Conductor;
pub use dielectric::{Attenuation, Dielectric};
pub use mirror::Mirror;
pub use phong::Phong;

use super::fresnel::FresnelModel;
use super::ior_stack::IorStack;
use super::normals::Normals;
use super::radiance::Radiance;
use super::texture::{Bump, MaterialTextures, NormalMap, TexPoint, TextureRef};
use super::thin_film::ThinFilm;
use crate::color::Rgb;

/// A surface's material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name from the file (for messages and statistics).
    pub name: String,
    /// The scattering model.
    pub model: Model,
    /// Emitted radiance (W·sr⁻¹·m⁻²), seen by camera and secondary rays.
    pub emission: Rgb,
    /// Texture multiplying `emission` (glTF `emissiveTexture`, sRGB).
    pub emission_texture: Option<TextureRef>,
    /// Whether its emission lights other surfaces: its triangles are sampled as a light
    /// ([`crate::shading::mesh_light`]). glTF and OBJ emission always does; in scene
    /// files, a material says `light = true`.
    pub light: bool,
    /// Tangent-space normal map (glTF `normalTexture`, OBJ `norm`).
    pub normal_map: Option<NormalMap>,
    /// Height map perturbing the shading normal (OBJ `bump`/`map_Bump`).
    pub bump: Option<Bump>,
    /// glTF `doubleSided`: informational for a ray tracer that culls nothing.
    pub double_sided: bool,
}

impl Default for Material {
    /// A grey Lambertian surface (ρ = 0.8).
    fn default() -> Self {
        Material {
            name: "default".into(),
            model: Model::Phong(Phong::default()),
            emission: Rgb::ZERO,
            emission_texture: None,
            light: false,
            normal_map: None,
            bump: None,
            double_sided: true,
        }
    }
}

/// The Whitted models.
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    /// Lambertian diffuse (ρ/π) plus a Blinn-Phong highlight and, optionally, a perfect
    /// mirror term weighted by `mirror` (Whitted's kₛ on the reflected ray).
    Phong(Phong),
    /// A perfect mirror: radiance kₛ·Lᵢ(r), r = d − 2(d·n)n.
    Mirror(Mirror),
    /// A dielectric interface (glass, water): Fresnel-weighted reflection and refraction.
    Dielectric(Dielectric),
    /// A polished metal: mirror reflection weighted by the Fresnel reflectance of its
    /// complex index of refraction η + i·k.
    Conductor(Conductor),
}

/// A ray arriving at a surface, as a material is asked about it.
#[derive(Clone, Copy, Debug)]
pub struct Incident<'a> {
    /// Unit direction of the ray.
    pub d: Vec3,
    /// The hit's normals, facing the ray.
    pub normals: &'a Normals,
    /// The media the ray travels in.
    pub media: &'a IorStack,
    /// The material's index in the scene (what the media stack records).
    pub material: u32,
    /// The Fresnel equations of dielectrics.
    pub fresnel: FresnelModel,
    /// Only the hero wavelength is alive (a dispersive interface has refracted the
    /// path).
    pub hero: bool,
}

/// What a lobe's ray is, for statistics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LobeKind {
    /// Mirror reflection.
    Reflection,
    /// Refraction.
    Refraction,
}

/// One ray a hit sends on: a delta lobe.
#[derive(Clone, Copy, Debug)]
pub struct Lobe<R> {
    /// Unit direction.
    pub dir: Vec3,
    /// The throughput it carries: the incoming throughput times the lobe's weight.
    pub throughput: R,
    /// The media it travels in.
    pub media: IorStack,
    /// Reflection or refraction.
    pub kind: LobeKind,
    /// Only the hero wavelength follows it.
    pub hero: bool,
}

impl<R> Lobe<R> {
    /// A reflection in direction `dir` with `throughput`, in the incident ray's media.
    #[inline]
    #[must_use]
    pub fn reflection(at: &Incident, dir: Vec3, throughput: R) -> Self {
        Lobe { dir, throughput, media: *at.media, kind: LobeKind::Reflection, hero: at.hero }
    }
}

/// The lobes of a hit, and what happened there.
#[derive(Clone, Copy, Debug)]
pub struct Scattered<R> {
    /// Up to two lobes, traced in this order.
    pub lobes: [Option<Lobe<R>>; 2],
    /// The ray was totally internally reflected.
    pub tir: bool,
    /// A dispersive refraction left the hero wavelength alone on the refracted ray.
    pub hero_split: bool,
}

impl<R> Scattered<R> {
    /// No lobe at all (a matte surface).
    #[must_use]
    pub fn none() -> Self {
        Scattered { lobes: [None, None], tir: false, hero_split: false }
    }

    /// One lobe, or none.
    #[must_use]
    pub fn one(lobe: Option<Lobe<R>>) -> Self {
        Scattered { lobes: [lobe, None], tir: false, hero_split: false }
    }
}

/// What a surface reflects from a light: f_r(ω_o, ω_i) = Σₖ cₖ·fₖ, colours cₖ times
/// scalar lobes fₖ (Phong: ρ·1/π + kₛ·lobe), so that each transport can upsample the
/// colours once per hit. A term whose colour is black is skipped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brdf {
    /// The (colour, factor) terms.
    pub terms: [(Rgb, f32); 2],
}

impl Model {
    /// True when the model's behaviour depends on the wavelength (the scene then needs
    /// spectral transport).
    #[must_use]
    pub fn is_dispersive(&self) -> bool {
        match self {
            Model::Dielectric(d) => d.ior.is_dispersive(),
            Model::Phong(_) | Model::Mirror(_) | Model::Conductor(_) => false,
        }
    }

    /// Why the model needs spectral transport, `None` when it does not: "dispersive"
    /// (its index varies with the wavelength) or "iridescent" (a thin film interferes).
    #[must_use]
    pub fn needs_spectral(&self) -> Option<&'static str> {
        if self.is_dispersive() {
            return Some("dispersive");
        }
        self.film().is_some().then_some("iridescent")
    }

    /// The thin film on the model's surface (dielectrics and conductors).
    #[must_use]
    pub fn film(&self) -> Option<&ThinFilm> {
        match self {
            Model::Dielectric(d) => d.film.as_ref(),
            Model::Conductor(c) => c.film.as_ref(),
            Model::Phong(_) | Model::Mirror(_) => None,
        }
    }

    /// True when the model reflects light from the light sources ([`Model::eval`] can
    /// be non-zero), so shadow rays are worth tracing.
    #[must_use]
    pub fn reflects_light(&self) -> bool {
        match self {
            Model::Phong(p) => p.is_lit(),
            Model::Mirror(_) | Model::Dielectric(_) | Model::Conductor(_) => false,
        }
    }

    /// f_r(ω_o, ω_i) for unit `wo` (toward the viewer) and `wi` (toward the light) about
    /// the unit shading normal `ns`; `None` when it is zero (below the surface, or a
    /// purely specular model).
    #[must_use]
    pub fn eval(&self, ns: Vec3, wo: Vec3, wi: Vec3) -> Option<Brdf> {
        match self {
            Model::Phong(p) => p.eval(ns, wo, wi),
            Model::Mirror(_) | Model::Dielectric(_) | Model::Conductor(_) => None,
        }
    }

    /// The lobes the ray `at`, carrying `throughput` at the wavelengths `wl`, sends on.
    #[inline(always)]
    #[must_use]
    pub fn scatter<R: Radiance>(&self, at: &Incident, throughput: R, wl: &R::Wavelengths) -> Scattered<R> {
        match self {
            Model::Phong(p) => p.scatter(at, throughput, wl),
            Model::Mirror(m) => m.scatter(at, throughput, wl),
            Model::Dielectric(d) => d.scatter(at, throughput, wl),
            Model::Conductor(c) => c.scatter(at, throughput, wl),
        }
    }

    /// The model with the colours of its textures `t` at `q` applied (itself,
    /// borrowed, when no texture colours it).
    #[must_use]
    pub fn textured<'a>(&'a self, t: &MaterialTextures, q: &TexPoint) -> Cow<'a, Model> {
        let film = |f: &Option<ThinFilm>| {
            f.as_ref().map(|f| {
                let [thickness, factor] = &t.film;
                f.at_texel(thickness.as_ref().map(|x| x.channel(q, 1)), factor.as_ref().map(|x| x.channel(q, 0)))
            })
        };
        match self {
            Model::Phong(p) if t.colors_phong() => Cow::Owned(Model::Phong(p.textured(t, q))),
            // Field by field: the film's texture references are not copied per hit.
            Model::Dielectric(d) if t.colors_film() => Cow::Owned(Model::Dielectric(Dielectric {
                ior: d.ior,
                transmission_tint: d.transmission_tint,
                reflection_tint: d.reflection_tint,
                attenuation: d.attenuation,
                thin_walled: d.thin_walled,
                film: film(&d.film),
            })),
            Model::Conductor(c) if t.colors_film() => Cow::Owned(Model::Conductor(Conductor {
                eta: c.eta,
                k: c.k,
                spectrum: c.spectrum,
                tint: c.tint,
                film: film(&c.film),
            })),
            _ => Cow::Borrowed(self),
        }
    }

    /// The dielectric, when the model is one: what shadow rays may pass and what
    /// absorbs inside.
    #[inline]
    #[must_use]
    pub fn as_dielectric(&self) -> Option<&Dielectric> {
        match self {
            Model::Dielectric(d) => Some(d),
            Model::Phong(_) | Model::Mirror(_) | Model::Conductor(_) => None,
        }
    }

    /// The textures of the model's thin film: (thickness, strength).
    #[must_use]
    pub fn film_textures(&self) -> [Option<&TextureRef>; 2] {
        self.film().map_or([None, None], |f| [f.thickness_texture.as_ref(), f.factor_texture.as_ref()])
    }

    /// The textures of the model's own parameters (the diffuse and specular colours).
    #[must_use]
    pub fn color_textures(&self) -> [Option<&TextureRef>; 2] {
        match self {
            Model::Phong(p) => [p.diffuse_texture.as_ref(), p.specular_texture.as_ref()],
            Model::Mirror(_) | Model::Dielectric(_) | Model::Conductor(_) => [None, None],
        }
    }
}

impl Material {
    /// True when the material reads any texture (its hits then get texture coordinates).
    #[must_use]
    pub fn is_textured(&self) -> bool {
        self.textures().next().is_some()
    }

    /// Every texture the material reads.
    pub fn textures(&self) -> impl Iterator<Item = &TextureRef> {
        let [d, s] = self.model.color_textures();
        let [thickness, factor] = self.model.film_textures();
        [
            d,
            s,
            thickness,
            factor,
            self.emission_texture.as_ref(),
            self.normal_map.as_ref().map(|n| &n.texture),
            self.bump.as_ref().map(|b| &b.texture),
        ]
        .into_iter()
        .flatten()
    }
}
