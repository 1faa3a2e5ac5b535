//! Lambertian diffuse plus a normalized Blinn-Phong highlight, and Whitted's optional
//! mirror term ([`Phong::mirror`]).
//!
//! f_r(ω_o, ω_i) = ρ/π + kₛ·(s + 8)/(8π)·(n·h)ˢ, h = (ω_o + ω_i)/|ω_o + ω_i|,
//!
//! with ρ the diffuse albedo, kₛ the specular colour and s the Blinn-Phong exponent
//! (OBJ `Ns`). The factor (s + 8)/(8π) makes the highlight approximately
//! energy-conserving, ∫ f_r cosθᵢ dωᵢ ≈ kₛ (T. Akenine-Möller, E. Haines, N. Hoffman,
//! "Real-Time Rendering", 3rd ed., §7.6, eq. 7.49; F. Giesen, "The Blinn-Phong
//! Normalization Zoo", 2009). A light of irradiance E⊥ at angle θ then reflects
//! L_o = f_r·E⊥·cosθ (Rendering Algorithms, "Diffuse and Phong/Blinn illumination").
//!
//! Scene files:
//!
//! ```toml
//! [material.red]
//! type = "phong"
//! diffuse = [0.8, 0.1, 0.1]   # ρ, default 0.8
//! specular = 0.04             # kₛ of the highlight, default 0
//! shininess = 64              # s, default 32
//! mirror = 0                  # Whitted's kₛ on a traced reflection, default 0
//! texture = { file = "wood.png" }   # multiplies diffuse; also specular_texture
//! ```

use std::f32::consts::{FRAC_1_PI, PI};

use glam::Vec3;

use serde::Deserialize;
use toml::Spanned;

use super::params::{Params, Surface, TextureDef, Triple};
use super::{Brdf, Incident, Lobe, Model, Scattered};
use crate::Result;
use crate::color::Rgb;
use crate::shading::radiance::Radiance;
use crate::shading::texture::{MaterialTextures, TexPoint, TextureRef};

/// Diffuse + Blinn-Phong parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Phong {
    /// Diffuse albedo ρ (Lambert: ρ/π).
    pub diffuse: Rgb,
    /// Texture multiplying `diffuse` (glTF baseColorTexture, OBJ `map_Kd`).
    pub diffuse_texture: Option<TextureRef>,
    /// Specular colour kₛ of the highlight.
    pub specular: Rgb,
    /// Texture multiplying `specular` (OBJ `map_Ks`).
    pub specular_texture: Option<TextureRef>,
    /// Blinn-Phong exponent (OBJ `Ns`).
    pub shininess: f32,
    /// Weight of a traced mirror reflection (OBJ illum 3, glTF metallic surfaces).
    pub mirror: Rgb,
}

impl Default for Phong {
    fn default() -> Self {
        Phong {
            diffuse: Rgb::splat(0.8),
            diffuse_texture: None,
            specular: Rgb::ZERO,
            specular_texture: None,
            shininess: 32.0,
            mirror: Rgb::ZERO,
        }
    }
}

impl Phong {
    /// f_r(ω_o, ω_i) for unit `n` (shading normal), `wo` (toward the viewer) and `wi`
    /// (toward the light), both on `n`'s side. Zero when either is below the surface.
    #[must_use]
    pub fn brdf(&self, n: Vec3, wo: Vec3, wi: Vec3) -> Rgb {
        let (cos_o, cos_i) = (n.dot(wo), n.dot(wi));
        if !(cos_o > 0.0 && cos_i > 0.0) {
            return Rgb::ZERO;
        }
        let diffuse = self.diffuse * FRAC_1_PI;
        if self.specular == Rgb::ZERO {
            return diffuse;
        }
        let h = (wo + wi).normalize_or_zero();
        let cos_h = n.dot(h).max(0.0);
        let s = self.shininess.max(0.0);
        diffuse + self.specular * ((s + 8.0) / (8.0 * PI) * cos_h.powf(s))
    }

    /// The scalar factors (a, b) of the BRDF f_r = ρ·a + kₛ·b (a = 1/π, b the normalised
    /// Blinn-Phong lobe of [`Self::brdf`]), for spectral shading; `None` when either
    /// direction is below the surface.
    #[must_use]
    pub fn brdf_factors(&self, n: Vec3, wo: Vec3, wi: Vec3) -> Option<(f32, f32)> {
        let (cos_o, cos_i) = (n.dot(wo), n.dot(wi));
        if !(cos_o > 0.0 && cos_i > 0.0) {
            return None;
        }
        if self.specular == Rgb::ZERO {
            return Some((FRAC_1_PI, 0.0));
        }
        let h = (wo + wi).normalize_or_zero();
        let cos_h = n.dot(h).max(0.0);
        let s = self.shininess.max(0.0);
        Some((FRAC_1_PI, (s + 8.0) / (8.0 * PI) * cos_h.powf(s)))
    }

    /// Radiance reflected toward `wo` from a light of irradiance `e_perp` (E⊥) arriving
    /// from `wi`: L_o = f_r(ω_o, ω_i)·E⊥·(n·ω_i).
    #[must_use]
    pub fn reflected(&self, n: Vec3, wo: Vec3, wi: Vec3, e_perp: Rgb) -> Rgb {
        self.brdf(n, wo, wi) * e_perp * n.dot(wi).max(0.0)
    }

    /// True when the material reflects light from light sources (ρ or kₛ non-zero).
    #[must_use]
    pub fn is_lit(&self) -> bool {
        self.diffuse != Rgb::ZERO || self.specular != Rgb::ZERO
    }

    /// f_r as ρ·(1/π) + kₛ·lobe ([`Self::brdf_factors`]); `None` when either direction
    /// is below the surface.
    #[inline]
    #[must_use]
    pub fn eval(&self, n: Vec3, wo: Vec3, wi: Vec3) -> Option<Brdf> {
        let (a, s) = self.brdf_factors(n, wo, wi)?;
        Some(Brdf { terms: [(self.diffuse, a), (self.specular, s)] })
    }

    /// Whitted's mirror term: the reflection weighted by [`Self::mirror`], when it is
    /// not black.
    #[inline]
    #[must_use]
    pub fn scatter<R: Radiance>(&self, at: &Incident, throughput: R, wl: &R::Wavelengths) -> Scattered<R> {
        Scattered::one(
            (self.mirror != Rgb::ZERO)
                .then(|| Lobe::reflection(at, at.normals.reflect(at.d), throughput.times_reflectance(self.mirror, wl))),
        )
    }

    /// This material with its diffuse and specular colours multiplied by their
    /// textures `t` at `q`.
    #[must_use]
    pub fn textured(&self, t: &MaterialTextures, q: &TexPoint) -> Phong {
        Phong {
            diffuse: t.diffuse.as_ref().map_or(self.diffuse, |t| self.diffuse * t.color(q)),
            diffuse_texture: None,
            specular: t.specular.as_ref().map_or(self.specular, |t| self.specular * t.color(q)),
            specular_texture: None,
            shininess: self.shininess,
            mirror: self.mirror,
        }
    }
}

/// `[material.NAME] type = "phong"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PhongDef {
    diffuse: Option<Triple>,
    specular: Option<Triple>,
    shininess: Option<Spanned<f32>>,
    mirror: Option<Triple>,
    emission: Option<Triple>,
    /// Whether the emission lights other surfaces.
    light: Option<Spanned<bool>>,
    /// Multiplies `diffuse`.
    texture: Option<Spanned<TextureDef>>,
    /// Multiplies `specular`.
    specular_texture: Option<Spanned<TextureDef>>,
    bump: Option<Spanned<TextureDef>>,
    normal_map: Option<Spanned<TextureDef>>,
    /// Refused: a film needs a Fresnel interface.
    iridescence: Option<Spanned<serde::de::IgnoredAny>>,
}

/// Reads a Phong material: `diffuse` (0.8), `specular` (0), `shininess` (32), `mirror`
/// (0), and colour textures `texture` (on the diffuse) and `specular_texture`.
pub(super) fn from_params<'i>(d: PhongDef, p: &impl Params<'i>) -> Result<(Model, Surface)> {
    p.no_film(&d.iridescence)?;
    let tex = |t: &Option<Spanned<TextureDef>>, field: &str| {
        t.as_ref().map(|t| p.texture(t, true, &p.what(field))).transpose()
    };
    let (diffuse_texture, specular_texture) =
        (tex(&d.texture, "texture")?, tex(&d.specular_texture, "specular_texture")?);
    let phong = Phong {
        shininess: p.positive(d.shininess.as_ref(), 32.0, "shininess")?,
        diffuse: p.color(d.diffuse, Rgb::splat(0.8), "diffuse")?,
        specular: p.color(d.specular, Rgb::ZERO, "specular")?,
        mirror: p.color(d.mirror, Rgb::ZERO, "mirror")?,
        diffuse_texture,
        specular_texture,
    };
    Ok((Model::Phong(phong), Surface { emission: d.emission, light: d.light, normal_map: d.normal_map, bump: d.bump }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::SplitMix64;

    #[test]
    fn lambert_is_albedo_over_pi() {
        let p = Phong { diffuse: Rgb::splat(0.5), ..Phong::default() };
        let wi = Vec3::new(1.0, 1.0, 0.0).normalize();
        assert_eq!(p.brdf(Vec3::Y, Vec3::Y, wi), Rgb::splat(0.5 / PI));
        let l = p.reflected(Vec3::Y, Vec3::Y, wi, Rgb::splat(2.0));
        assert!((l.x - 0.5 / PI * 2.0 * wi.y).abs() < 1e-7);
        assert_eq!(p.brdf(Vec3::Y, Vec3::Y, -wi), Rgb::ZERO, "light below the surface");
    }

    #[test]
    fn highlight_peaks_at_the_half_vector() {
        let p = Phong { diffuse: Rgb::ZERO, specular: Rgb::ONE, shininess: 50.0, ..Phong::default() };
        let peak = p.brdf(Vec3::Y, Vec3::Y, Vec3::Y).x;
        assert!((peak - 58.0 / (8.0 * PI)).abs() < 1e-6);
        let off = p.brdf(Vec3::Y, Vec3::Y, Vec3::new(0.5, 1.0, 0.0).normalize()).x;
        assert!(off < 0.5 * peak);
    }

    #[test]
    fn normalized_highlight_reflects_about_ks() {
        // Monte Carlo ∫ f_r cosθᵢ dωᵢ over the hemisphere at normal view (seeded):
        // the (s+8)/(8π) normalization keeps it near 1 for s from 8 to 1000.
        for s in [8.0, 32.0, 128.0, 1000.0] {
            let p = Phong { diffuse: Rgb::ZERO, specular: Rgb::ONE, shininess: s, ..Phong::default() };
            let mut rng = SplitMix64(11);
            let n = 400_000;
            let mut sum = 0.0f64;
            for _ in 0..n {
                let mut w = rng.unit_vector();
                w.y = w.y.abs();
                sum += f64::from(p.reflected(Vec3::Y, Vec3::Y, w, Rgb::ONE).x);
            }
            let albedo = sum / f64::from(n) * 2.0 * std::f64::consts::PI;
            assert!((0.85..=1.15).contains(&albedo), "s = {s}: albedo {albedo}");
        }
    }
}
