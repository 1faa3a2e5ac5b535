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
//! * `film`: a thin film on the surface ([`crate::shading::thin_film`]): F is the
//!   film's interference reflectance over the interface (per wavelength in spectral
//!   transport, the glTF extension's RGB evaluation in RGB), mixed by its strength;
//!   the transmitted weight is 1 − F per wavelength, the directions are unchanged.
//!
//! Radiance is not scaled by η² across the interface (Whitted's model; the factors
//! cancel on paths that enter and leave a closed object).
//!
//! Scene files: `type = "dielectric"`, `ior = 1.5` (or a preset, or a dispersion
//! formula: see [`IorDef`]), `tint = [1, 1, 1]`, `reflection_tint = [1, 1, 1]`,
//! `attenuation = { color = [0.8, 0.9, 1.0], distance = 2.0 }`, `thin_walled = false`,
//! `iridescence = { thickness = 400, ior = 1.3, factor = 1 }` (see
//! [`super::params::FilmDef`]).

use glam::Vec3;

use serde::Deserialize;
use serde::de::IgnoredAny;
use toml::Spanned;

use super::params::{FilmDef, Params, Surface, Triple};
use super::{Incident, Lobe, LobeKind, Model, Scattered};
use crate::Result;
use crate::color::Rgb;
use crate::shading::fresnel::{FresnelModel, fresnel};
use crate::shading::ior::{Ior, IorDef};
use crate::shading::ior_stack::IorStack;
use crate::shading::radiance::Radiance;
use crate::shading::spectrum::{Spectrum, Wavelengths};
use crate::shading::thin_film::{Substrate, ThinFilm, at_wavelength};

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
    /// A thin film on the surface (glTF `KHR_materials_iridescence`).
    pub film: Option<ThinFilm>,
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
            film: None,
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
        let n = R::ior(&self.ior, wl);
        let s = self.split(at, n);
        let (reflected, transmitted) = match self.film(&s) {
            // The film's F per wavelength, 1 − F transmitted. One index for every
            // wavelength the ray carries (a dispersive index only on a hero path, which
            // carries one), so the stack is built once (not at all in RGB), and F of
            // the bare interface is the split's.
            Some(film) => {
                let cell = std::cell::OnceCell::new();
                let stack = || {
                    cell.get_or_init(|| {
                        let (n1, n3) = self.film_media(at, n);
                        film.stack(at.normals.cos_theta(at.d), n1, Substrate::Dielectric(n3))
                    })
                };
                let f = R::per_wavelength(
                    wl,
                    || self.film_reflectance_rgb(film, at, n),
                    |l| film.mix(s.f, at_wavelength(stack(), l)),
                );
                let t = throughput * f.complement();
                (
                    (throughput * f).times_reflectance(self.reflection_tint, wl),
                    t.times_reflectance(self.transmission_tint, wl),
                )
            }
            None => (
                throughput.fresnel_weighted(s.f, self.reflection_tint, wl),
                throughput.fresnel_weighted(1.0 - s.f, self.transmission_tint, wl),
            ),
        };
        let reflect = Lobe::reflection(at, s.reflected, reflected);
        let refract = s.transmitted.map(|(dir, media)| Lobe {
            dir,
            throughput: transmitted,
            media,
            kind: LobeKind::Refraction,
            hero: at.hero,
        });
        Scattered { lobes: [Some(reflect), refract], tir: s.tir, hero_split: false }
    }

    /// The film that changes F at a hit split as `s`: none without a film, where it is
    /// off, under total internal reflection and on a perfect reflector (F = 1 there
    /// whatever lies on the surface).
    #[inline]
    fn film(&self, s: &Split) -> Option<&ThinFilm> {
        self.film.as_ref().filter(|f| !f.is_off() && s.transmitted.is_some())
    }

    /// The indices of the film's three media for the ray `at` and the material's index
    /// `n`: (incident, beyond), the film between them on the material's outside.
    #[inline]
    fn film_media(&self, at: &Incident, n: f32) -> (f32, f32) {
        let (into, outer) = self.side(at);
        if into { (outer, n) } else { (n, outer) }
    }

    /// F with the film at index `n` and `lambda` nm: the film's reflectance over the
    /// interface mixed with the bare interface's by its strength; 1 where the bare
    /// interface reflects everything (total internal reflection, grazing incidence,
    /// n = ∞).
    #[must_use]
    pub fn film_reflectance(&self, film: &ThinFilm, at: &Incident, n: f32, lambda: f32) -> f32 {
        let base = self.reflectance_at(at)(n);
        if base == 1.0 {
            return 1.0;
        }
        let (n1, n3) = self.film_media(at, n);
        film.mix(base, film.reflectance(at.normals.cos_theta(at.d), n1, Substrate::Dielectric(n3), lambda))
    }

    /// [`Self::film_reflectance`] in RGB transport, with the film's RGB evaluation.
    #[must_use]
    pub fn film_reflectance_rgb(&self, film: &ThinFilm, at: &Incident, n: f32) -> Rgb {
        let base = self.reflectance_at(at)(n);
        if base == 1.0 {
            return Rgb::ONE;
        }
        let (n1, n3) = self.film_media(at, n);
        film.reflectance_rgb(at.normals.cos_theta(at.d), n1, Rgb::splat(n3)).map(|f| film.mix(base, f))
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
        let f = match self.film.as_ref().filter(|f| !f.is_off()) {
            Some(film) => {
                let mut f = [0.0; C];
                for ((f, &n), &l) in f.iter_mut().zip(&n).zip(wl.lambda_slots()) {
                    *f = self.film_reflectance(film, at, n, l);
                }
                f
            }
            None => self.reflectances(at, &n),
        };
        let f = Spectrum::from_slots(wl.len(), f);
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
        let n = self.ior.rgb();
        let pass = self.shadow_fresnel(cos_theta_1, entering, model, n);
        match self.film.as_ref().filter(|f| !f.is_off()) {
            Some(film) if pass > 0.0 => {
                let (n1, n3) = if entering || self.thin_walled { (1.0, n) } else { (n, 1.0) };
                let f = film.reflectance_rgb(cos_theta_1, n1, Rgb::splat(n3)).map(|f| film.mix(1.0 - pass, f));
                (Rgb::ONE - f) * self.transmission_tint
            }
            _ => pass * self.transmission_tint,
        }
    }

    /// 1 − F of [`Self::shadow_transmittance`] at `lambda` nm, without the tint: at
    /// n(λ), through the film when there is one.
    #[must_use]
    pub fn shadow_pass(&self, cos_theta_1: f32, entering: bool, model: FresnelModel, lambda: f32) -> f32 {
        let n = if self.ior.is_dispersive() { self.ior.at(lambda) } else { self.ior.rgb() };
        let pass = self.shadow_fresnel(cos_theta_1, entering, model, n);
        match self.film.as_ref().filter(|f| !f.is_off()) {
            Some(film) if pass > 0.0 => {
                let (n1, n3) = if entering || self.thin_walled { (1.0, n) } else { (n, 1.0) };
                let f = film.reflectance(cos_theta_1, n1, Substrate::Dielectric(n3), lambda);
                1.0 - film.mix(1.0 - pass, f)
            }
            _ => pass,
        }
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
    iridescence: Option<Spanned<FilmDef>>,
    emission: Option<Triple>,
    /// Whether the emission lights other surfaces.
    light: Option<Spanned<bool>>,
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
        film: match &d.iridescence {
            Some(f) => p.film(f)?,
            None => None,
        },
    });
    Ok((model, Surface { emission: d.emission, light: d.light, ..Surface::default() }))
}

#[cfg(test)]
#[path = "dielectric_tests.rs"]
mod tests;
