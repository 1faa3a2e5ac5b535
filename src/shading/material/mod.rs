//! Materials: one of the Whitted models ([`Model`], one file each) plus what every
//! surface may have: emission, a normal map or bump map, and whether it is
//! double-sided.

pub mod dielectric;
pub mod mirror;
pub mod phong;

pub use dielectric::{Attenuation, Dielectric};
pub use mirror::Mirror;
pub use phong::Phong;

use super::texture::{Bump, NormalMap, TextureRef};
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
    /// A perfect mirror: radiance kₛ·Lᵢ(r), r = d − 2(d·n)n (metals).
    Mirror(Mirror),
    /// A dielectric interface (glass, water): Fresnel-weighted reflection and refraction.
    Dielectric(Dielectric),
}

impl Material {
    /// True when the material reads any texture (its hits then get texture coordinates).
    #[must_use]
    pub fn is_textured(&self) -> bool {
        self.textures().next().is_some()
    }

    /// Every texture the material reads.
    pub fn textures(&self) -> impl Iterator<Item = &TextureRef> {
        let (d, s) = match &self.model {
            Model::Phong(p) => (p.diffuse_texture.as_ref(), p.specular_texture.as_ref()),
            _ => (None, None),
        };
        [
            d,
            s,
            self.emission_texture.as_ref(),
            self.normal_map.as_ref().map(|n| &n.texture),
            self.bump.as_ref().map(|b| &b.texture),
        ]
        .into_iter()
        .flatten()
    }
}
