//! A perfect mirror (Rendering Algorithms, "Mirror reflection"): L(x, d) = kₛ·Lᵢ(x, r)
//! with r = d − 2(d·n)n, traced recursively up to the render's `max_depth`. The same
//! lobe serves [`super::Phong::mirror`] (Whitted's kₛ on the
//! reflected ray of a shiny surface).
//!
//! Scene files: `type = "mirror"`, `reflectance = [0.9, 0.9, 0.9]` (kₛ per channel,
//! default 0.9).

use serde::Deserialize;
use serde::de::IgnoredAny;
use toml::Spanned;

use super::params::{Params, Surface, TextureDef, Triple};
use super::{Incident, Lobe, Model, Scattered};
use crate::Result;
use crate::color::Rgb;
use crate::shading::radiance::Radiance;

/// A perfect mirror of reflectance kₛ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// kₛ, per channel.
    pub reflectance: Rgb,
}

impl Mirror {
    /// The reflection of `at` about the shading normal ([`super::Normals::reflect`]),
    /// weighted by kₛ.
    #[inline]
    #[must_use]
    pub fn scatter<R: Radiance>(&self, at: &Incident, throughput: R, wl: &R::Wavelengths) -> Scattered<R> {
        let dir = at.normals.reflect(at.d);
        Scattered::one(Some(Lobe::reflection(at, dir, throughput.times_reflectance(self.reflectance, wl))))
    }
}

/// `[material.NAME] type = "mirror"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MirrorDef {
    reflectance: Option<Triple>,
    emission: Option<Triple>,
    /// Whether the emission lights other surfaces.
    light: Option<Spanned<bool>>,
    texture: Option<Spanned<IgnoredAny>>,
    bump: Option<Spanned<TextureDef>>,
    normal_map: Option<Spanned<TextureDef>>,
    /// Refused: a film needs a Fresnel interface.
    iridescence: Option<Spanned<IgnoredAny>>,
}

/// Reads a mirror: `reflectance` (0.9).
pub(super) fn from_params<'i>(d: MirrorDef, p: &impl Params<'i>) -> Result<(Model, Surface)> {
    p.no_texture(&d.texture)?;
    p.no_film(&d.iridescence)?;
    let reflectance = p.color(d.reflectance, Rgb::splat(0.9), "reflectance")?;
    Ok((
        Model::Mirror(Mirror { reflectance }),
        Surface { emission: d.emission, light: d.light, normal_map: d.normal_map, bump: d.bump },
    ))
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::shading::fresnel::FresnelModel;
    use crate::shading::{IorStack, Normals};

    #[test]
    fn mirror_reflects_with_its_reflectance() {
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        let at = Incident {
            d,
            normals: &Normals::new(Vec3::Y, Vec3::Y, d),
            media: &IorStack::VACUUM,
            material: 0,
            fresnel: FresnelModel::Exact,
            hero: false,
        };
        let m = Mirror { reflectance: Rgb::new(0.9, 0.8, 0.7) };
        let s = m.scatter(&at, Rgb::splat(0.5), &());
        let lobe = s.lobes[0].unwrap();
        assert!((lobe.dir - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-7);
        assert_eq!(lobe.throughput, Rgb::new(0.45, 0.4, 0.35));
        assert_eq!(lobe.kind, super::super::LobeKind::Reflection);
        assert!(s.lobes[1].is_none() && !s.tir);
    }
}
