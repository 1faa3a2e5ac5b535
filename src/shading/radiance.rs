//! What a ray carries: radiance and throughput as RGB, or as a spectrum over the camera
//! sample's wavelengths. The Whitted integrator and the materials are written once,
//! over [`Radiance`]; its two implementations are the only place where the transports
//! differ, apart from dispersive refraction, where the wavelengths part: the hero goes
//! on alone ([`Radiance::split_dispersive`]) or each wavelength on its own ray
//! ([`Radiance::split_each`]).
//!
//! Each operation keeps the exact arithmetic its transport has always done (the order
//! of the products differs between them, so that RGB multiplies colours as colours and
//! spectral transport upsamples once and then works per wavelength): a refactoring of
//! the integrator must not change a single pixel.
//!
//! * RGB ([`Rgb`]): colours are used as they are; dispersive IORs are evaluated at
//!   [`super::ior::RGB_WAVELENGTH_NM`].
//! * Spectral ([`Spectrum`]): reflectances are upsampled by Smits, lights and emission
//!   by Smits·D65 (Smits·Planck for blackbody lights), absorption is
//!   c(λ)^(ℓ/d) with the attenuation colour upsampled; see [`super::spectrum`].

use std::fmt::Debug;
use std::ops::{AddAssign, Mul, MulAssign};

use super::fresnel::FresnelModel;
use super::ior::Ior;
use super::light::LightColor;
use super::material::{Attenuation, Brdf, Dielectric, Incident, Lobe, Scattered};
use super::spectrum::{Spectrum, Wavelengths};
use crate::color::Rgb;

/// Radiance (or a throughput: a weight on radiance) as one transport carries it.
pub trait Radiance: Copy + Debug + Mul<Output = Self> + MulAssign + AddAssign {
    /// What a camera sample of this transport is taken at: nothing for RGB, the
    /// sample's wavelengths for spectra.
    type Wavelengths;
    /// The transport of a branch that only the hero wavelength follows (after a
    /// dispersive refraction): spectra of one slot. RGB never splits.
    type Hero: Radiance<Hero = Self::Hero>;
    /// Reflectances upsampled once per hit, for direct lighting: the colours
    /// themselves in RGB.
    type Albedo;
    /// Whether a dispersive refraction can part this transport's wavelengths: false in
    /// RGB and on one-wavelength branches, so that their code has no split path.
    const SPLITS: bool;

    /// 1 at every wavelength.
    fn one(wl: &Self::Wavelengths) -> Self;
    /// 0 at every wavelength.
    fn zero(wl: &Self::Wavelengths) -> Self;
    /// True when every value is 0.
    fn is_black(&self) -> bool;
    /// The largest value, for the throughput cutoff.
    fn max_value(&self) -> f32;

    /// Emitted radiance `rgb`, or `None` where the transport adds nothing for it.
    fn emitted(rgb: Rgb, wl: &Self::Wavelengths) -> Option<Self>;
    /// A light's irradiance `irradiance` (W/m², RGB) in its colour.
    fn light(irradiance: Rgb, color: &LightColor, wl: &Self::Wavelengths) -> Self;
    /// This throughput times the reflectance `rgb` (a mirror's kₛ).
    fn times_reflectance(self, rgb: Rgb, wl: &Self::Wavelengths) -> Self;
    /// This throughput times a Fresnel weight `f` and a tint (a dielectric's branches).
    fn fresnel_weighted(self, f: f32, tint: Rgb, wl: &Self::Wavelengths) -> Self;
    /// This throughput after `length` inside the absorbing medium `a` (Beer–Lambert).
    fn absorbed(self, a: &Attenuation, length: f32, wl: &Self::Wavelengths) -> Self;
    /// 1 − this value at every wavelength (what a lossless layer transmits of what it
    /// reflects).
    fn complement(self) -> Self;
    /// A value computed per wavelength by `at(λ)`, or as the colour `rgb()` in RGB.
    fn per_wavelength(wl: &Self::Wavelengths, rgb: impl FnOnce() -> Rgb, at: impl Fn(f32) -> f32) -> Self;

    /// The upsampled colours of `brdf`, once per hit.
    fn albedo(brdf: &Brdf, wl: &Self::Wavelengths) -> Self::Albedo;
    /// f_r·E⊥·cosθ: the radiance `brdf` reflects from a light of irradiance `light` at
    /// incidence cosine `cos`.
    fn reflected(brdf: &Brdf, albedo: &Self::Albedo, cos: f32, light: Self) -> Self;

    /// The index of refraction this transport refracts by when all its wavelengths
    /// share one ray.
    fn ior(ior: &Ior, wl: &Self::Wavelengths) -> f32;
    /// The branches of a hit on the dispersive interface `d` by a ray that carries
    /// every wavelength, each of which refracts its own way; `None` in RGB, which
    /// never splits, and for an IOR that does not vary.
    fn split_dispersive(
        d: &Dielectric,
        at: &Incident,
        throughput: Self,
        wl: &Self::Wavelengths,
    ) -> Option<Scattered<Self>>;
    /// What a shadow ray keeps crossing the dielectric `d` (transmissive shadows) at
    /// `incidence` (cosθ₁, entering): this throughput times (1 − F)·tint.
    fn shadow_filtered(
        self,
        d: &Dielectric,
        incidence: (f32, bool),
        model: FresnelModel,
        wl: &Self::Wavelengths,
    ) -> Self;

    /// The branches of a hit on the dispersive interface `d` by a ray that carries
    /// every wavelength, split ([`crate::scene::settings::DispersionMode::Split`]): the
    /// reflection, returned, keeps every wavelength; the refraction of each wavelength
    /// `i` goes to `each(i, lobe)`, along its own direction and carrying its own slot.
    /// RGB never splits: the lobes of [`Dielectric::scatter`].
    fn split_each(
        d: &Dielectric,
        at: &Incident,
        throughput: Self,
        wl: &Self::Wavelengths,
        each: &mut impl FnMut(usize, Lobe<Self::Hero>),
    ) -> Scattered<Self>;

    /// What a branch of one wavelength stands for, for the cutoff (1 in RGB): N for
    /// the hero, whose single wavelength carries N times its share, 1 for a wavelength
    /// split off on its own ([`Wavelengths::hero_weight`]).
    fn hero_weight(wl: &Self::Wavelengths) -> usize;
    /// True when a camera ray starts with the hero alone (spectra of one wavelength).
    fn starts_hero(wl: &Self::Wavelengths) -> bool;
    /// The wavelengths of a branch that carries one: the hero's (`None`) or those of
    /// slot `i` split off on its own (`Some(i)`).
    fn single_wavelengths(wl: &Self::Wavelengths, slot: Option<usize>) -> <Self::Hero as Radiance>::Wavelengths;
    /// This value cut down to slot `i`.
    fn to_slot(self, i: usize) -> Self::Hero;
    /// Writes slot `i` back.
    fn set_slot(&mut self, i: usize, value: Self::Hero);
}

impl Radiance for Rgb {
    type Wavelengths = ();
    type Hero = Rgb;
    type Albedo = ();
    const SPLITS: bool = false;

    #[inline]
    fn one((): &()) -> Self {
        Rgb::ONE
    }

    #[inline]
    fn zero((): &()) -> Self {
        Rgb::ZERO
    }

    #[inline]
    fn is_black(&self) -> bool {
        *self == Rgb::ZERO
    }

    #[inline]
    fn max_value(&self) -> f32 {
        self.max_element()
    }

    #[inline]
    fn emitted(rgb: Rgb, (): &()) -> Option<Self> {
        Some(rgb)
    }

    #[inline]
    fn light(irradiance: Rgb, color: &LightColor, (): &()) -> Self {
        irradiance * color.tint
    }

    #[inline]
    fn times_reflectance(self, rgb: Rgb, (): &()) -> Self {
        self * rgb
    }

    #[inline]
    fn fresnel_weighted(self, f: f32, tint: Rgb, (): &()) -> Self {
        self * (f * tint)
    }

    #[inline]
    fn absorbed(self, a: &Attenuation, length: f32, (): &()) -> Self {
        self * a.transmittance(length)
    }

    #[inline]
    fn complement(self) -> Self {
        Rgb::ONE - self
    }

    #[inline]
    fn per_wavelength((): &(), rgb: impl FnOnce() -> Rgb, _at: impl Fn(f32) -> f32) -> Self {
        rgb()
    }

    #[inline]
    fn albedo(_brdf: &Brdf, (): &()) {}

    #[inline]
    fn reflected(brdf: &Brdf, (): &(), cos: f32, light: Self) -> Self {
        let [(c0, f0), (c1, f1)] = brdf.terms;
        let mut f = c0 * f0;
        if c1 != Rgb::ZERO {
            f += c1 * f1;
        }
        f * light * cos
    }

    #[inline]
    fn ior(ior: &Ior, (): &()) -> f32 {
        ior.rgb()
    }

    #[inline]
    fn split_dispersive(_d: &Dielectric, _at: &Incident, _t: Self, (): &()) -> Option<Scattered<Self>> {
        None
    }

    #[inline]
    fn shadow_filtered(self, d: &Dielectric, (cos, entering): (f32, bool), model: FresnelModel, (): &()) -> Self {
        self * d.shadow_transmittance(cos, entering, model)
    }

    #[inline]
    fn split_each(
        d: &Dielectric,
        at: &Incident,
        t: Self,
        (): &(),
        _each: &mut impl FnMut(usize, Lobe<Self>),
    ) -> Scattered<Self> {
        d.scatter(at, t, &())
    }

    #[inline]
    fn hero_weight((): &()) -> usize {
        1
    }

    #[inline]
    fn starts_hero((): &()) -> bool {
        false
    }

    #[inline]
    fn single_wavelengths((): &(), _slot: Option<usize>) {}

    #[inline]
    fn to_slot(self, _i: usize) -> Self {
        self
    }

    #[inline]
    fn set_slot(&mut self, _i: usize, value: Self) {
        *self = value;
    }
}

impl<const C: usize> Radiance for Spectrum<C> {
    type Wavelengths = Wavelengths<C>;
    type Hero = Spectrum<1>;
    type Albedo = [Spectrum<C>; 2];
    const SPLITS: bool = C > 1;

    #[inline]
    fn one(wl: &Wavelengths<C>) -> Self {
        Spectrum::splat(wl.len(), 1.0)
    }

    #[inline]
    fn zero(wl: &Wavelengths<C>) -> Self {
        Spectrum::zero(wl.len())
    }

    #[inline]
    fn is_black(&self) -> bool {
        Spectrum::is_black(self)
    }

    #[inline]
    fn max_value(&self) -> f32 {
        Spectrum::max_value(self)
    }

    #[inline]
    fn emitted(rgb: Rgb, wl: &Wavelengths<C>) -> Option<Self> {
        (rgb != Rgb::ZERO).then(|| wl.illuminant(rgb))
    }

    #[inline]
    fn light(irradiance: Rgb, color: &LightColor, wl: &Wavelengths<C>) -> Self {
        wl.light(irradiance, color.blackbody.as_ref())
    }

    /// Upsampled white is exactly 1 at every wavelength, so it is not multiplied.
    #[inline]
    fn times_reflectance(self, rgb: Rgb, wl: &Wavelengths<C>) -> Self {
        if rgb == Rgb::ONE { self } else { self * wl.reflectance(rgb) }
    }

    #[inline]
    fn fresnel_weighted(self, f: f32, tint: Rgb, wl: &Wavelengths<C>) -> Self {
        self.scaled(f).times_reflectance(tint, wl)
    }

    /// c(λ)^(ℓ/d), c the upsampled attenuation colour clamped to [0, 1].
    #[inline]
    fn absorbed(mut self, a: &Attenuation, length: f32, wl: &Wavelengths<C>) -> Self {
        if length == 0.0 || a.sigma() == Rgb::ZERO {
            return self;
        }
        let ratio = length / a.distance;
        let c = wl.reflectance(a.color);
        for (x, &c) in self.values_mut().iter_mut().zip(c.values()) {
            *x *= c.clamp(0.0, 1.0).powf(ratio);
        }
        self
    }

    #[inline]
    fn complement(mut self) -> Self {
        self.values_mut().iter_mut().for_each(|x| *x = 1.0 - *x);
        self
    }

    #[inline]
    fn per_wavelength(wl: &Wavelengths<C>, _rgb: impl FnOnce() -> Rgb, at: impl Fn(f32) -> f32) -> Self {
        Spectrum::from_slots(wl.len(), wl.lambda_slots().map(at))
    }

    #[inline]
    fn albedo(brdf: &Brdf, wl: &Wavelengths<C>) -> Self::Albedo {
        brdf.terms.map(|(c, _)| wl.reflectance(c))
    }

    #[inline]
    fn reflected(brdf: &Brdf, albedo: &Self::Albedo, cos: f32, light: Self) -> Self {
        let [(_, f0), (_, f1)] = brdf.terms;
        let mut f = albedo[0].scaled(f0 * cos);
        if f1 > 0.0 {
            f += albedo[1].scaled(f1 * cos);
        }
        f * light
    }

    /// n, or on a hero-only path n(λ₀) for a dispersive IOR.
    #[inline]
    fn ior(ior: &Ior, wl: &Wavelengths<C>) -> f32 {
        if ior.is_dispersive() { ior.at(wl.lambdas()[0]) } else { ior.rgb() }
    }

    #[inline]
    fn split_dispersive(d: &Dielectric, at: &Incident, t: Self, wl: &Wavelengths<C>) -> Option<Scattered<Self>> {
        d.ior.is_dispersive().then(|| d.split_spectrum(at, t, wl))
    }

    fn shadow_filtered(
        mut self,
        d: &Dielectric,
        (cos, entering): (f32, bool),
        model: FresnelModel,
        wl: &Wavelengths<C>,
    ) -> Self {
        if d.ior.is_dispersive() || d.film.as_ref().is_some_and(|f| !f.is_off()) {
            for (x, &lambda) in self.values_mut().iter_mut().zip(wl.lambdas()) {
                *x *= d.shadow_pass(cos, entering, model, lambda);
            }
        } else {
            self = self.scaled(d.shadow_fresnel(cos, entering, model, d.ior.rgb()));
        }
        self.times_reflectance(d.transmission_tint, wl)
    }

    #[inline]
    fn split_each(
        d: &Dielectric,
        at: &Incident,
        t: Self,
        wl: &Wavelengths<C>,
        each: &mut impl FnMut(usize, Lobe<Spectrum<1>>),
    ) -> Scattered<Self> {
        if d.ior.is_dispersive() && !d.thin_walled { d.split_each(at, t, wl, each) } else { d.scatter(at, t, wl) }
    }

    #[inline]
    fn hero_weight(wl: &Wavelengths<C>) -> usize {
        wl.hero_weight()
    }

    #[inline]
    fn starts_hero(wl: &Wavelengths<C>) -> bool {
        wl.len() == 1
    }

    #[inline]
    fn single_wavelengths(wl: &Wavelengths<C>, slot: Option<usize>) -> Wavelengths<1> {
        match slot {
            None => wl.hero(),
            Some(i) => wl.single(i),
        }
    }

    #[inline]
    fn to_slot(self, i: usize) -> Spectrum<1> {
        Spectrum::splat(1, self.values()[i])
    }

    #[inline]
    fn set_slot(&mut self, i: usize, value: Spectrum<1>) {
        self.values_mut()[i] = value.values()[0];
    }
}
