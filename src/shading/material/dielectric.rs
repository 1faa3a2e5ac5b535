//! A dielectric interface: glass, water, diamond (Rendering Algorithms, "Specular
//! refraction", "Fresnel equations"; T. Whitted, "An Improved Illumination Model for
//! Shaded Display", CACM 23(6), 1980).
//!
//! At each hit both branches are traced: the mirror reflection with weight F and the
//! refraction by Snell's law with weight 1 − F; past the critical angle only the
//! reflection, with weight 1 (total internal reflection). n_g decides the side: a ray
//! with n_g·d < 0 enters, from the medium on top of its [`IorStack`] (n₁) into the
//! material (n₂); a ray leaving goes from the material into the medium outside it.
//!
//! * `ior`: n (dispersive models are evaluated at 589.3 nm in RGB, per wavelength in
//!   spectral transport; see [`crate::shading::ior`] and [`Split`]);
//!   `Ior::Constant(∞)` is a perfect reflector (F = 1, nothing transmitted).
//! * `transmission_tint`, `reflection_tint`: multiply the two branches (default white).
//! * `attenuation`: Beer–Lambert absorption inside, σ = −ln(color)/distance per
//!   channel, transmittance exp(−σ·ℓ) over the length ℓ travelled inside.
//! * `thin_walled`: a sheet of no thickness: the ray passes straight through with
//!   weight 1 − F (no bending, no change of medium), plus the reflection F.
//!
//! Radiance is not scaled by η² across the interface (Whitted's model; the factors
//! cancel on paths that enter and leave a closed object).
//!
//! Scene files: `type = "dielectric"`, `ior = 1.5` (or a preset, or a dispersion
//! formula: see [`IorDef`]), `tint = [1, 1, 1]`, `reflection_tint = [1, 1, 1]`,
//! `attenuation = { color = [0.8, 0.9, 1.0], distance = 2.0 }`, `thin_walled = false`.

use glam::Vec3;

use serde::Deserialize;
use serde::de::IgnoredAny;
use toml::Spanned;

use super::params::{Params, Surface, Triple};
use super::{Incident, Lobe, LobeKind, Model, Scattered};
use crate::Result;
use crate::color::Rgb;
use crate::shading::fresnel::{FresnelModel, fresnel};
use crate::shading::ior::{Ior, IorDef};
use crate::shading::ior_stack::IorStack;
use crate::shading::radiance::Radiance;
use crate::shading::spectrum::{Spectrum, Wavelengths};

/// A dielectric: index of refraction, tint and absorption.
#[derive(Clone, Debug, PartialEq)]
pub struct Dielectric {
    /// Index of refraction of the inside relative to vacuum, possibly wavelength-dependent.
    pub ior: Ior,
    /// Multiplies transmitted radiance at each crossing (glTF base colour of transmissive
    /// materials, OBJ `Tf`); white for clear glass.
    pub transmission_tint: Rgb,
    /// Multiplies reflected radiance; white for clear glass.
    pub reflection_tint: Rgb,
    /// Beer–Lambert absorption inside the volume.
    pub attenuation: Option<Attenuation>,
    /// A thin sheet (glTF `thickness` 0): rays pass straight through, refracted twice.
    pub thin_walled: bool,
}

impl Default for Dielectric {
    /// Clear glass, n = 1.5.
    fn default() -> Self {
        Dielectric {
            ior: Ior::Constant(1.5),
            transmission_tint: Rgb::ONE,
            reflection_tint: Rgb::ONE,
            attenuation: None,
            thin_walled: false,
        }
    }
}

/// Beer–Lambert attenuation as glTF's `KHR_materials_volume` gives it: light that
/// travels `distance` inside keeps `color` of its radiance; σ = −ln(color)/distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// Remaining fraction per channel after `distance`.
    pub color: Rgb,
    /// Distance (scene units) at which `color` remains.
    pub distance: f32,
}

/// The geometry and scalar Fresnel weights of a dielectric hit at one index n, before
/// the tints: what [`Dielectric::scatter`] builds on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// The mirror direction.
    pub reflected: Vec3,
    /// The reflected fraction F (1 under TIR and for perfect reflectors).
    pub f: f32,
    /// The refracted direction and the media behind the interface; `None` under total
    /// internal reflection and for perfect reflectors. Its weight is 1 − F.
    pub transmitted: Option<(Vec3, IorStack)>,
    /// True when the ray was totally internally reflected.
    pub tir: bool,
}

impl Dielectric {
    /// The two branches of the ray `at`: the mirror reflection with weight
    /// F·reflection tint and the refraction by Snell's law with weight (1 − F)·
    /// transmission tint (the reflection alone, weight 1, under total internal
    /// reflection), at one index of refraction for every wavelength the ray carries
    /// ([`Radiance::ior`]), except where a dispersive interface refracts each its own
    /// way ([`Radiance::split_dispersive`], [`Self::split_spectrum`]).
    ///
    /// η = n₂/n₁ with (n₁, n₂) = (n_outside, n) entering and (n, n_outside) leaving,
    /// F = [`fresnel`](model, cosθ₁, η), cosθ₁ = −d·n_s.
    #[inline]
    #[must_use]
    pub fn scatter<R: Radiance>(&self, at: &Incident, throughput: R, wl: &R::Wavelengths) -> Scattered<R> {
        if !at.hero
            && let Some(s) = R::split_dispersive(self, at, throughput, wl)
        {
            return s;
        }
        let s = self.split(at, R::ior(&self.ior, wl));
        let reflect = Lobe::reflection(at, s.reflected, throughput.fresnel_weighted(s.f, self.reflection_tint, wl));
        let refract = s.transmitted.map(|(dir, media)| Lobe {
            dir,
            throughput: throughput.fresnel_weighted(1.0 - s.f, self.transmission_tint, wl),
            media,
            kind: LobeKind::Refraction,
            hero: at.hero,
        });
        Scattered { lobes: [Some(reflect), refract], tir: s.tir, hero_split: false }
    }

    /// The branches of a dispersive interface hit by a ray carrying every wavelength
    /// (the hero-wavelength split; see [`crate::shading::spectrum`]): the reflection
    /// keeps every wavelength, each weighted by its own F(λᵢ); the refraction bends each
    /// wavelength its own way, so it goes on with the hero λ₀ alone, weighted
    /// (1 − F(λ₀))·N ([`Spectrum::hero_only`]). A thin sheet bends nothing: every
    /// wavelength passes along d, weighted 1 − F(λᵢ).
    #[must_use]
    pub fn split_spectrum<const C: usize>(
        &self,
        at: &Incident,
        throughput: Spectrum<C>,
        wl: &Wavelengths<C>,
    ) -> Scattered<Spectrum<C>> {
        let (n, f, reflect) = self.dispersive_reflection(at, throughput, wl);
        // The hero's refraction: its F is f's first entry.
        let s = self.split(at, n[0]);
        let refract = s.transmitted.map(|(dir, media)| {
            let t = transmitted(throughput, f);
            let (t, hero) = if self.thin_walled { (t, false) } else { (t.hero_only(), true) };
            Lobe {
                dir,
                throughput: t.times_reflectance(self.transmission_tint, wl),
                media,
                kind: LobeKind::Refraction,
                hero,
            }
        });
        let hero_split = refract.is_some_and(|r| r.hero);
        Scattered { lobes: [Some(reflect), refract], tir: s.tir, hero_split }
    }

    /// The branches of a dispersive interface hit by a ray carrying every wavelength,
    /// split (Whitted's tree extended over wavelengths): the reflection is returned, as
    /// in [`Self::split_spectrum`]; the refraction of each λᵢ goes to
    /// `each(i, lobe)`, bent by n(λᵢ) into media that record n(λᵢ), carrying its own
    /// slot of the throughput times (1 − F(λᵢ))·tint, unweighted (every wavelength is
    /// traced, so none stands for the others); one past its critical angle sends
    /// nothing. For a solid (not thin-walled) dispersive material.
    pub fn split_each<const C: usize>(
        &self,
        at: &Incident,
        throughput: Spectrum<C>,
        wl: &Wavelengths<C>,
        each: &mut impl FnMut(usize, Lobe<Spectrum<1>>),
    ) -> Scattered<Spectrum<C>> {
        let (n, f, reflect) = self.dispersive_reflection(at, throughput, wl);
        let t = transmitted(throughput, f).times_reflectance(self.transmission_tint, wl);
        let mut tir = true;
        for (i, (&n, &t)) in n.iter().zip(t.values()).enumerate() {
            let s = self.split(at, n);
            tir &= s.tir;
            if let Some((dir, media)) = s.transmitted {
                let throughput = Spectrum::splat(1, t);
                each(i, Lobe { dir, throughput, media, kind: LobeKind::Refraction, hero: true });
            }
        }
        Scattered { lobes: [Some(reflect), None], tir, hero_split: !tir }
    }

    /// What both ways of parting a dispersive hit's wavelengths ([`Self::split_spectrum`],
    /// [`Self::split_each`]) start from: the indices n(λᵢ), the reflectances F(λᵢ), and
    /// the reflection, which keeps every wavelength, each weighted by its own F(λᵢ).
    #[inline]
    fn dispersive_reflection<const C: usize>(
        &self,
        at: &Incident,
        throughput: Spectrum<C>,
        wl: &Wavelengths<C>,
    ) -> ([f32; C], Spectrum<C>, Lobe<Spectrum<C>>) {
        let n = self.ior.at_each(wl.lambda_slots());
        let f = Spectrum::from_slots(wl.len(), self.reflectances(at, &n));
        let reflected = (throughput * f).times_reflectance(self.reflection_tint, wl);
        (n, f, Lobe { hero: false, ..Lobe::reflection(at, at.normals.reflect(at.d), reflected) })
    }

    /// The geometry and Fresnel weight of [`Self::scatter`] for the ray `at` at the
    /// index `n` (this material's n at one wavelength), without the tints.
    #[must_use]
    pub fn split(&self, at: &Incident, n: f32) -> Split {
        let Incident { d, normals, media: stack, material, fresnel: model, .. } = *at;
        let reflected = normals.reflect(d);
        if n.is_infinite() {
            return Split { reflected, f: 1.0, transmitted: None, tir: false };
        }
        let (into, outer) = self.side(at);
        let inside = if self.thin_walled {
            *stack
        } else if into {
            stack.entered(material, n)
        } else {
            stack.left(material)
        };
        let eta = eta(into, outer, n);
        let cos_theta_1 = normals.cos_theta(d);
        let refracted = if self.thin_walled { normals.refract(d, eta).map(|_| d) } else { normals.refract(d, eta) };
        match refracted {
            None => Split { reflected, f: 1.0, transmitted: None, tir: true },
            Some(t) => {
                Split { reflected, f: fresnel(model, cos_theta_1, eta), transmitted: Some((t, inside)), tir: false }
            }
        }
    }

    /// F of [`Self::split`] as a function of the index n, for one hit: the same value
    /// as `split(at, n).f` for every n, without the directions and media that `split`
    /// builds. The outer medium's index is looked up once; spectral transport calls it
    /// for each wavelength at a dispersive hit.
    pub fn reflectance_at(&self, at: &Incident) -> impl Fn(f32) -> f32 {
        let (into, outer) = self.side(at);
        let Incident { d, normals, fresnel: model, .. } = *at;
        let cos_theta_1 = normals.cos_theta(d);
        move |n: f32| {
            if n.is_infinite() {
                return 1.0;
            }
            let eta = eta(into, outer, n);
            if normals.refract(d, eta).is_none() { 1.0 } else { fresnel(model, cos_theta_1, eta) }
        }
    }

    /// F of [`Self::reflectance_at`] at each of the indices `n` (one per wavelength), equal
    /// to it bit for bit, in `n`'s order. Where the shading normal is the geometric one
    /// (flat facets), refraction can fail only where F is 1 anyway, so F needs no
    /// refracted direction and the wavelengths are computed side by side; elsewhere
    /// each takes [`Self::reflectance_at`]'s path.
    #[must_use]
    pub fn reflectances<const C: usize>(&self, at: &Incident, n: &[f32; C]) -> [f32; C] {
        let Incident { d, normals, fresnel: model, .. } = *at;
        let cos_theta_1 = normals.cos_theta(d);
        if normals.ns != normals.ng || cos_theta_1.is_nan() {
            return n.map(self.reflectance_at(at));
        }
        // With n_s = n_g, `Normals::refract` fails exactly when sin²θ₂ (from the same
        // cosθ₁) is NaN or above 1, where `fresnel` gives 1.
        let (into, outer) = self.side(at);
        let mut f = [0.0; C];
        for (f, &n) in f.iter_mut().zip(n) {
            let x = fresnel(model, cos_theta_1, eta(into, outer, n));
            *f = if n.is_infinite() { 1.0 } else { x };
        }
        f
    }

    /// Which way a hit crosses this material, for [`Self::split`] and
    /// [`Self::reflectance_at`]: whether the ray goes into it (always, for a thin
    /// sheet, which has no inside), and the index of the medium on the other side of
    /// the interface from the material (the top of the ray's media going in, the
    /// medium around the material coming out).
    fn side(&self, at: &Incident) -> (bool, f32) {
        let into = self.thin_walled || at.normals.entering;
        (into, if into { at.media.ior() } else { at.media.ior_outside(at.material) })
    }

    /// What a shadow ray keeps crossing this surface when shadows are transmissive:
    /// (1 − F)·transmission tint, F against vacuum (η = n entering, 1/n leaving; no
    /// refraction of the shadow ray). Zero for perfect reflectors and under TIR.
    #[must_use]
    pub fn shadow_transmittance(&self, cos_theta_1: f32, entering: bool, model: FresnelModel) -> Rgb {
        self.shadow_fresnel(cos_theta_1, entering, model, self.ior.rgb()) * self.transmission_tint
    }

    /// 1 − F of [`Self::shadow_transmittance`] at the index `n`, without the tint.
    #[must_use]
    pub fn shadow_fresnel(&self, cos_theta_1: f32, entering: bool, model: FresnelModel, n: f32) -> f32 {
        if n.is_infinite() {
            return 0.0;
        }
        let eta = if entering || self.thin_walled { n } else { 1.0 / n };
        1.0 - fresnel(model, cos_theta_1, eta)
    }
}

/// throughput·(1 − F(λᵢ)) per wavelength: what a dispersive hit's refraction carries,
/// before the tint.
#[inline]
fn transmitted<const C: usize>(throughput: Spectrum<C>, mut f: Spectrum<C>) -> Spectrum<C> {
    f.values_mut().iter_mut().for_each(|x| *x = 1.0 - *x);
    throughput * f
}

/// η = n₂/n₁ across an interface between the material (index `n`) and the medium of
/// index `outer`: n/outer going `into` the material, outer/n coming out.
#[inline]
fn eta(into: bool, outer: f32, n: f32) -> f32 {
    if into { n / outer } else { outer / n }
}

impl Attenuation {
    /// Beer–Lambert coefficient σ = −ln(color)/distance per channel (≥ 0; ∞ for a
    /// channel with color 0; 0 for a non-positive or infinite distance).
    #[must_use]
    pub fn sigma(&self) -> Rgb {
        if self.distance.is_nan() || self.distance <= 0.0 || self.distance.is_infinite() {
            return Rgb::ZERO;
        }
        let s = |c: f32| if c >= 1.0 { 0.0 } else { -(c.max(0.0)).ln() / self.distance };
        Rgb::new(s(self.color.x), s(self.color.y), s(self.color.z))
    }

    /// Transmittance exp(−σ·ℓ) over the length ℓ (scene units) travelled inside;
    /// exactly 1 for ℓ = 0.
    #[must_use]
    pub fn transmittance(&self, length: f32) -> Rgb {
        let sigma = self.sigma();
        let t = |s: f32| if s == 0.0 || length == 0.0 { 1.0 } else { (-s * length).exp() };
        Rgb::new(t(sigma.x), t(sigma.y), t(sigma.z))
    }
}

/// `[material.NAME] type = "dielectric"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DielectricDef {
    ior: Option<Spanned<IorDef>>,
    tint: Option<Triple>,
    reflection_tint: Option<Triple>,
    attenuation: Option<AttenuationDef>,
    #[serde(default)]
    thin_walled: bool,
    emission: Option<Triple>,
    texture: Option<Spanned<IgnoredAny>>,
}

/// Beer–Lambert: `color` remains after `distance`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AttenuationDef {
    color: Triple,
    distance: Spanned<f32>,
}

/// Reads a dielectric: `ior` (1.5; see [`IorDef`]), `tint` and `reflection_tint`
/// (white), `attenuation = { color, distance }`, `thin_walled` (false).
pub(super) fn from_params<'i>(d: DielectricDef, p: &impl Params<'i>) -> Result<(Model, Surface)> {
    p.no_texture(&d.texture)?;
    let ior = match &d.ior {
        Some(i) => {
            Ior::from_def(i.get_ref()).map_err(|m| p.error(Some(i.span()), format!("{}: {m}", p.what("ior"))))?
        }
        None => Ior::Constant(1.5),
    };
    let attenuation = match &d.attenuation {
        Some(a) => Some(Attenuation {
            distance: p.positive(Some(&a.distance), 1.0, "attenuation distance")?,
            color: p.color(Some(a.color), Rgb::ONE, "attenuation color")?,
        }),
        None => None,
    };
    let model = Model::Dielectric(Dielectric {
        ior,
        transmission_tint: p.color(d.tint, Rgb::ONE, "tint")?,
        reflection_tint: p.color(d.reflection_tint, Rgb::ONE, "reflection_tint")?,
        attenuation,
        thin_walled: d.thin_walled,
    });
    Ok((model, Surface { emission: d.emission, ..Surface::default() }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::fresnel::fresnel_dielectric;
    use crate::shading::normals::Normals;

    fn glass(n: f32) -> Dielectric {
        Dielectric { ior: Ior::Constant(n), ..Dielectric::default() }
    }

    #[test]
    fn reflectance_at_is_the_fresnel_weight_of_split() {
        // Entering and leaving, thin and solid, with a shading normal off the geometric
        // one, across and beyond the critical angle, both Fresnel models: bit-equal,
        // for one index at a time and for all at once.
        let stack = IorStack::VACUUM.entered(1, 1.33);
        let mut rng = crate::geom::SplitMix64(7);
        for k in 0..4000 {
            let thin_walled = k % 4 == 3;
            let dl = Dielectric { ior: Ior::Constant(1.5), thin_walled, ..Dielectric::default() };
            let dir = |r: &mut crate::geom::SplitMix64| {
                Vec3::new(r.next_f32() - 0.5, r.next_f32() - 0.5, r.next_f32() - 0.5).normalize_or(Vec3::Y)
            };
            let (d, ng) = (dir(&mut rng), dir(&mut rng));
            let ns = (ng + 0.3 * dir(&mut rng)).normalize();
            let normals = Normals::new(ng, ns, d);
            let inside = if normals.entering { stack } else { stack.entered(2, 1.5) };
            for model in [FresnelModel::Exact, FresnelModel::Schlick] {
                let indices = [1.0, 1.2, 1.5, 2.42, f32::INFINITY, 1.0 / 1.33, 1.33, 1.7];
                // Also with n_s = n_g, where `reflectances` takes its shortcut.
                for (normals, flat) in [(normals, false), (Normals { ns: normals.ng, ..normals }, true)] {
                    let at = Incident { d, normals, media: &inside, material: 2, fresnel: model, hero: false };
                    let f = dl.reflectance_at(&at);
                    let all = dl.reflectances(&at, &indices);
                    for (&n, f_all) in indices.iter().zip(all) {
                        let split = dl.split(&at, n);
                        assert_eq!(f(n).to_bits(), split.f.to_bits(), "case {k}, n = {n}, {model:?}, flat {flat}");
                        assert_eq!(
                            f_all.to_bits(),
                            split.f.to_bits(),
                            "all: case {k}, n = {n}, {model:?}, flat {flat}"
                        );
                    }
                }
            }
        }
    }

    /// The RGB lobes of `dl` (material `id`) for a ray of direction `d` in `media`, with
    /// throughput 1, so that their throughputs are their weights: (reflection,
    /// refraction, TIR).
    fn lobes(
        dl: &Dielectric,
        id: u32,
        d: Vec3,
        media: &IorStack,
        fresnel: FresnelModel,
    ) -> (Lobe<Rgb>, Option<Lobe<Rgb>>, bool) {
        let at = Incident { d, normals: Normals::new(Vec3::Y, Vec3::Y, d), media, material: id, fresnel, hero: false };
        let s = dl.scatter(&at, Rgb::ONE, &());
        (s.lobes[0].expect("a reflection"), s.lobes[1], s.tir)
    }

    #[test]
    fn entering_glass_splits_by_fresnel_and_pushes_the_medium() {
        let d = Vec3::new(0.6, -0.8, 0.0);
        let (r, t, tir) = lobes(&glass(1.5), 4, d, &IorStack::VACUUM, FresnelModel::Exact);
        let f = fresnel_dielectric(0.8, 1.5);
        assert!(!tir);
        assert_eq!((r.throughput, r.kind), (Rgb::splat(f), LobeKind::Reflection));
        let t = t.unwrap();
        assert_eq!((t.throughput, t.kind), (Rgb::splat(1.0 - f), LobeKind::Refraction));
        assert!((t.dir.x - 0.6 / 1.5).abs() < 1e-6, "sinθ₂ = sinθ₁/1.5");
        assert_eq!((t.media.ior(), t.media.top_material()), (1.5, Some(4)));
    }

    #[test]
    fn leaving_past_the_critical_angle_reflects_totally() {
        // Inside glass, 60° from the normal > θ_c = 41.8°, through the top face of a
        // slab (outward normal +Y) from inside.
        let d = Vec3::new(60f32.to_radians().sin(), 60f32.to_radians().cos(), 0.0);
        assert!(!Normals::new(Vec3::Y, Vec3::Y, d).entering);
        let inside = IorStack::VACUUM.entered(4, 1.5);
        let (r, t, tir) = lobes(&glass(1.5), 4, d, &inside, FresnelModel::Schlick);
        assert!(tir && t.is_none());
        assert_eq!(r.throughput, Rgb::ONE);
        assert!(r.dir.y < 0.0, "reflected back into the glass");
    }

    #[test]
    fn index_one_is_invisible_and_infinity_a_mirror() {
        let d = Vec3::new(0.3, -0.9, 0.1).normalize();
        let (r, t, _) = lobes(&glass(1.0), 0, d, &IorStack::VACUUM, FresnelModel::Exact);
        assert_eq!(r.throughput, Rgb::ZERO);
        let t = t.unwrap();
        assert_eq!((t.dir, t.throughput), (d, Rgb::ONE));
        let (r, t, tir) = lobes(&glass(f32::INFINITY), 0, d, &IorStack::VACUUM, FresnelModel::Exact);
        assert_eq!((r.throughput, t.is_none(), tir), (Rgb::ONE, true, false));
    }

    #[test]
    fn thin_walls_pass_straight_through() {
        let d = Vec3::new(0.6, -0.8, 0.0);
        let sheet = Dielectric { thin_walled: true, ..glass(1.5) };
        let (r, t, _) = lobes(&sheet, 2, d, &IorStack::VACUUM, FresnelModel::Exact);
        let t = t.unwrap();
        assert_eq!((t.dir, t.media), (d, IorStack::VACUUM));
        assert_eq!(t.throughput + r.throughput, Rgb::ONE);
    }

    #[test]
    fn nested_media_use_the_ratio_of_indices() {
        // Glass (1.5) inside water (1.33): leaving the glass at normal incidence
        // reflects ((1.33/1.5 − 1)/(1.33/1.5 + 1))², not the glass/air 4%.
        let stack = IorStack::VACUUM.entered(1, 1.33).entered(2, 1.5);
        let (r, t, _) = lobes(&glass(1.5), 2, Vec3::Y, &stack, FresnelModel::Exact);
        let eta = 1.33f32 / 1.5;
        assert_eq!(r.throughput.x, ((eta - 1.0) / (eta + 1.0)).powi(2));
        assert_eq!(t.unwrap().media.ior(), 1.33);
    }

    #[test]
    fn a_dispersive_refraction_leaves_the_hero_alone() {
        let d = Vec3::new(0.6, -0.8, 0.0);
        let at = Incident {
            d,
            normals: Normals::new(Vec3::Y, Vec3::Y, d),
            media: &IorStack::VACUUM,
            material: 3,
            fresnel: FresnelModel::Exact,
            hero: false,
        };
        let flint = Dielectric { ior: Ior::Cauchy { a: 1.6, b: 0.02, c: 0.0 }, ..Dielectric::default() };
        let wl = Wavelengths::<4>::sample(4, 0.3);
        let s = flint.scatter(&at, Spectrum::splat(4, 1.0), &wl);
        let (r, t) = (s.lobes[0].unwrap(), s.lobes[1].unwrap());
        assert!(s.hero_split && t.hero && !r.hero);
        // The reflection keeps every wavelength, each with its own F(λ).
        for (i, &lambda) in wl.lambdas().iter().enumerate() {
            let n = flint.ior.at(lambda);
            assert_eq!(r.throughput.values()[i], fresnel_dielectric(0.8, n), "λ = {lambda}");
        }
        // The refraction carries the hero alone, ×4, bent by n(λ₀).
        let n0 = flint.ior.at(wl.lambdas()[0]);
        assert_eq!(t.throughput.values(), [4.0 * (1.0 - fresnel_dielectric(0.8, n0)), 0.0, 0.0, 0.0]);
        assert!((t.dir.x - 0.6 / n0).abs() < 1e-6);
        // On the hero's own path the same interface refracts by n(λ₀), unsplit.
        let hero = flint.scatter(&Incident { hero: true, ..at }, Spectrum::splat(1, 1.0), &wl.hero());
        assert!(!hero.hero_split && hero.lobes[1].unwrap().hero);
        assert_eq!(hero.lobes[1].unwrap().dir, t.dir);
    }

    #[test]
    fn a_split_refraction_sends_every_wavelength_its_own_way() {
        let flint = Dielectric { ior: Ior::Cauchy { a: 1.6, b: 0.02, c: 0.0 }, ..Dielectric::default() };
        let wl = Wavelengths::<8>::sample(8, 0.3);
        // Entering at 36.9°: every wavelength refracts, by its own n(λ).
        let d = Vec3::new(0.6, -0.8, 0.0);
        let normals = Normals::new(Vec3::Y, Vec3::Y, d);
        let at =
            Incident { d, normals, media: &IorStack::VACUUM, material: 3, fresnel: FresnelModel::Exact, hero: false };
        let mut lobes = Vec::new();
        let s = flint.split_each(&at, Spectrum::splat(8, 1.0), &wl, &mut |i, l| lobes.push((i, l)));
        // The reflection is the hero split's, bit for bit; there is no shared refraction.
        let hero = flint.split_spectrum(&at, Spectrum::splat(8, 1.0), &wl);
        let (r, h) = (s.lobes[0].unwrap(), hero.lobes[0].unwrap());
        assert_eq!((r.throughput, r.dir, r.hero), (h.throughput, h.dir, false));
        assert!(s.lobes[1].is_none() && s.hero_split && !s.tir);
        assert_eq!(lobes.iter().map(|(i, _)| *i).collect::<Vec<_>>(), (0..8).collect::<Vec<_>>());
        for (i, l) in &lobes {
            let n = flint.ior.at(wl.lambdas()[*i]);
            let f = fresnel_dielectric(0.8, n);
            assert_eq!(l.throughput.values(), [1.0 - f], "unweighted: every wavelength is traced");
            assert_eq!(r.throughput.values()[*i] + l.throughput.values()[0], 1.0, "R + T = 1 at λ{i}");
            assert!((l.dir.x - 0.6 / n).abs() < 1e-6, "sinθ₂ = sinθ₁/n(λ{i})");
            assert_eq!((l.media.ior(), l.kind, l.hero), (n, LobeKind::Refraction, true));
        }
        // Leaving at 36.8°, between the critical angles of the shortest and longest
        // wavelengths: those with n·sin θ > 1 reflect totally and send nothing on.
        let theta = 36.8f32.to_radians();
        let d = Vec3::new(theta.sin(), theta.cos(), 0.0);
        let inside = IorStack::VACUUM.entered(3, 1.7);
        let normals = Normals::new(Vec3::Y, Vec3::Y, d);
        let at = Incident { d, normals, media: &inside, material: 3, fresnel: FresnelModel::Exact, hero: false };
        let mut lobes = Vec::new();
        let s = flint.split_each(&at, Spectrum::splat(8, 1.0), &wl, &mut |i, l| lobes.push((i, l)));
        let total: Vec<usize> = (0..8).filter(|&i| flint.ior.at(wl.lambdas()[i]) * theta.sin() > 1.0).collect();
        assert!(!total.is_empty() && total.len() < 8, "{total:?}");
        assert_eq!(lobes.len(), 8 - total.len());
        assert!(lobes.iter().all(|(i, _)| !total.contains(i)));
        for &i in &total {
            assert_eq!(s.lobes[0].unwrap().throughput.values()[i], 1.0, "λ{i} reflects totally");
        }
        assert!(!s.tir && s.hero_split, "some wavelengths refract");
    }

    #[test]
    fn beer_lambert_keeps_color_after_distance() {
        let a = Attenuation { color: Rgb::new(0.5, 0.25, 1.0), distance: 2.0 };
        let t = a.transmittance(2.0);
        assert!((t - Rgb::new(0.5, 0.25, 1.0)).abs().max_element() < 1e-6);
        assert!((a.transmittance(4.0).x - 0.25).abs() < 1e-6);
        assert_eq!(a.transmittance(0.0), Rgb::ONE);
        let black = Attenuation { color: Rgb::ZERO, distance: 1.0 };
        assert_eq!(black.transmittance(1e-3), Rgb::ZERO);
        assert_eq!(black.transmittance(0.0), Rgb::ONE);
    }

    #[test]
    fn shadow_transmittance_is_one_minus_f() {
        let g = glass(1.5);
        assert_eq!(g.shadow_transmittance(1.0, true, FresnelModel::Exact), Rgb::splat(0.96));
        assert_eq!(g.shadow_transmittance(0.1, false, FresnelModel::Exact), Rgb::ZERO, "TIR");
        assert_eq!(glass(f32::INFINITY).shadow_transmittance(1.0, true, FresnelModel::Exact), Rgb::ZERO);
    }
}
