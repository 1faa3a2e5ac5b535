//! A polished metal: perfect specular reflection weighted by the Fresnel reflectance of
//! a conductor, whose index of refraction is complex, η + i·k (k the extinction
//! coefficient). Nothing is transmitted: the light that enters a metal is absorbed
//! within a few nanometres.
//!
//! With η and k relative to the incident medium (the top of the ray's media stack, n₀:
//! η/n₀ and k/n₀), θ the angle of incidence, the unpolarised reflectance is
//! F = (R_s + R_p)/2 with (M. Born, E. Wolf, "Principles of Optics", 7th ed., §14.2;
//! in this real form M. Pharr, W. Jakob, G. Humphreys, "Physically Based Rendering",
//! 3rd ed., §8.2.1, eq. 8.3, `FrConductor`; pbrt-v4's `FrComplex` evaluates the same
//! equations in complex arithmetic):
//!
//! * a² + b² = √((η² − k² − sin²θ)² + 4η²k²), a = √((a² + b² + η² − k² − sin²θ)/2),
//! * R_s = (a² + b² − 2a·cosθ + cos²θ)/(a² + b² + 2a·cosθ + cos²θ),
//! * R_p = R_s·(cos²θ(a² + b²) − 2a·cosθ·sin²θ + sin⁴θ)/(cos²θ(a² + b²) + 2a·cosθ·sin²θ + sin⁴θ).
//!
//! At normal incidence F = ((η − 1)² + k²)/((η + 1)² + k²), at grazing incidence 1; with
//! k = 0 it is the dielectric's exact Fresnel reflectance, total internal reflection
//! included ([`crate::shading::fresnel::fresnel_dielectric`]).
//!
//! η and k are given per RGB channel, or as a spectrum: a table of (λ nm, η, k) samples,
//! linearly interpolated (and held constant beyond its ends). In RGB transport F is
//! computed per channel; in spectral transport a tabulated conductor's F is computed at
//! each sampled wavelength ([`Radiance::per_wavelength`]), and an RGB one's F(θ) colour
//! is upsampled as a reflectance is. A conductor does not split paths: every wavelength
//! leaves along the one mirror direction.
//!
//! A thin film on the metal (`film`, [`crate::shading::thin_film`]: tempered steel,
//! anodised titanium) replaces F by the film's interference reflectance over the metal,
//! mixed by its strength: per wavelength in spectral transport, with η(λ) and k(λ)
//! from the table, or for a conductor given per RGB channel interpolated linearly
//! between [`RGB_WAVELENGTHS_NM`] (held beyond them); in RGB transport by the glTF
//! extension's RGB evaluation, which reads the metal as the dielectric of its
//! normal-incidence reflectance.
//!
//! Scene files: `type = "conductor"`, `preset = "gold"` (see [`PRESETS`]) or
//! `eta = [r, g, b]` and `k = [r, g, b]` (or one number each), `tint = [1, 1, 1]`
//! (multiplies the reflection), `iridescence = { thickness = 400, ior = 1.3 }`.

use serde::Deserialize;
use serde::de::IgnoredAny;
use toml::Spanned;

use super::params::{FilmDef, Params, Surface, TextureDef, Triple};
use super::{Incident, Lobe, Model, Scattered};
use crate::Result;
use crate::color::Rgb;
use crate::shading::radiance::Radiance;
use crate::shading::thin_film::{Substrate, ThinFilm, ior_from_f0};

/// The wavelengths (nm) at which a tabulated conductor's η and k are taken for RGB
/// transport: the CIE 1931 RGB primaries (700, 546.1 and 435.8 nm), the monochromatic
/// lights of the colour-matching experiment behind the RGB channels.
pub const RGB_WAVELENGTHS_NM: [f32; 3] = [700.0, 546.1, 435.8];

/// A conductor's optical constants sampled over a spectrum: (λ nm, η, k), λ increasing.
pub type NkTable = &'static [[f32; 3]];

/// A conductor: complex index of refraction η + i·k, relative to vacuum.
#[derive(Clone, Debug, PartialEq)]
pub struct Conductor {
    /// η per RGB channel (RGB transport).
    pub eta: Rgb,
    /// k per RGB channel (RGB transport).
    pub k: Rgb,
    /// η(λ) and k(λ), for spectral transport; `None`: the RGB values' F is upsampled.
    pub spectrum: Option<NkTable>,
    /// Multiplies the reflection (white: the metal's own colour only).
    pub tint: Rgb,
    /// A thin film on the metal (glTF `KHR_materials_iridescence`).
    pub film: Option<ThinFilm>,
}

impl Conductor {
    /// A conductor of η and k per channel (no spectrum), untinted.
    #[must_use]
    pub fn rgb(eta: Rgb, k: Rgb) -> Self {
        Conductor { eta, k, spectrum: None, tint: Rgb::ONE, film: None }
    }

    /// The conductor of a spectrum, its RGB η and k the table at [`RGB_WAVELENGTHS_NM`].
    #[must_use]
    pub fn tabulated(table: NkTable) -> Self {
        let [r, g, b] = RGB_WAVELENGTHS_NM.map(|l| nk_at(table, l));
        Conductor {
            eta: Rgb::new(r.0, g.0, b.0),
            k: Rgb::new(r.1, g.1, b.1),
            spectrum: Some(table),
            tint: Rgb::ONE,
            film: None,
        }
    }

    /// The preset `name` of [`PRESETS`] (`aluminum` is `aluminium`).
    #[must_use]
    pub fn preset(name: &str) -> Option<Self> {
        let name = if name == "aluminum" { "aluminium" } else { name };
        PRESETS.iter().find(|(n, _)| *n == name).map(|(_, t)| Self::tabulated(t))
    }

    /// The conductor whose reflectance at normal incidence is `f0` per channel (glTF's
    /// base colour of a metal), clamped to [0, 1]: η = 1 and k = 2√(F₀/(1 − F₀)).
    ///
    /// With η = 1 the normal-incidence reflectance k²/(4 + k²) is F₀ exactly, and F rises
    /// to 1 at grazing incidence as every conductor's does. It is O. Gulbrandsen's
    /// k(r, n) = √(((n + 1)²r − (n − 1)²)/(1 − r)) at n = 1 ("Artist Friendly Metallic
    /// Fresnel", JCGT 3(4), 2014), which his edge tint reaches for every r (his n ranges
    /// from (1 − r)/(1 + r) ≤ 1 to (1 + √r)/(1 − √r) ≥ 1): glTF gives no edge tint, and
    /// n = 1 needs none. k is computed in f64 and F₀ = 1 gives k = ∞ (F = 1).
    #[must_use]
    pub fn from_f0(f0: Rgb) -> Self {
        let k = |f: f32| {
            let f = f64::from(f.clamp(0.0, 1.0));
            if f >= 1.0 { f32::INFINITY } else { (2.0 * (f / (1.0 - f)).sqrt()) as f32 }
        };
        Conductor::rgb(Rgb::ONE, Rgb::new(k(f0.x), k(f0.y), k(f0.z)))
    }

    /// F per RGB channel at incidence cosine `cos_theta`, from a medium of index
    /// `outside`.
    #[must_use]
    pub fn reflectance_rgb(&self, cos_theta: f32, outside: f32) -> Rgb {
        let f = |eta: f32, k: f32| fresnel_conductor(cos_theta, eta / outside, k / outside);
        Rgb::new(f(self.eta.x, self.k.x), f(self.eta.y, self.k.y), f(self.eta.z, self.k.z))
    }

    /// The mirror reflection of `at` about the shading normal, weighted by F(cosθ) (per
    /// channel, or per wavelength for a spectrum) and the tint; the incident medium is
    /// the top of `at`'s media stack.
    #[inline]
    #[must_use]
    pub fn scatter<R: Radiance>(&self, at: &Incident, throughput: R, wl: &R::Wavelengths) -> Scattered<R> {
        let dir = at.normals.reflect(at.d);
        let (cos, outside) = (at.normals.cos_theta(at.d), at.media.ior());
        let film = self.film.as_ref().filter(|f| !f.is_off());
        let weighted = match (film, self.spectrum) {
            (Some(film), _) => {
                let f = R::per_wavelength(
                    wl,
                    || self.film_reflectance_rgb(film, cos, outside),
                    |l| self.film_reflectance(film, cos, outside, l),
                );
                (throughput * f).times_reflectance(self.tint, wl)
            }
            (None, Some(table)) => {
                let f = R::per_wavelength(
                    wl,
                    || self.reflectance_rgb(cos, outside),
                    |l| {
                        let (eta, k) = nk_at(table, l);
                        fresnel_conductor(cos, eta / outside, k / outside)
                    },
                );
                (throughput * f).times_reflectance(self.tint, wl)
            }
            (None, None) => throughput.times_reflectance(self.reflectance_rgb(cos, outside) * self.tint, wl),
        };
        Scattered::one(Some(Lobe::reflection(at, dir, weighted)))
    }

    /// η and k at `lambda` nm: the table's, or for a conductor given per channel,
    /// interpolated between [`RGB_WAVELENGTHS_NM`].
    #[must_use]
    pub fn nk(&self, lambda: f32) -> (f32, f32) {
        match self.spectrum {
            Some(table) => nk_at(table, lambda),
            None => {
                let [r, g, b] = RGB_WAVELENGTHS_NM;
                let rgb = [[b, self.eta.z, self.k.z], [g, self.eta.y, self.k.y], [r, self.eta.x, self.k.x]];
                nk_at(&rgb, lambda)
            }
        }
    }

    /// F with the film at incidence cosine `cos` from a medium of index `outside`, at
    /// `lambda` nm: the film's reflectance over the metal mixed with the bare metal's
    /// by its strength.
    #[must_use]
    pub fn film_reflectance(&self, film: &ThinFilm, cos: f32, outside: f32, lambda: f32) -> f32 {
        let (eta, k) = self.nk(lambda);
        let base = fresnel_conductor(cos, eta / outside, k / outside);
        film.mix(base, film.reflectance(cos, outside, Substrate::Conductor { eta, k }, lambda))
    }

    /// [`Self::film_reflectance`] in RGB transport: the film's RGB evaluation over the
    /// dielectric of the metal's normal-incidence reflectance per channel.
    #[must_use]
    pub fn film_reflectance_rgb(&self, film: &ThinFilm, cos: f32, outside: f32) -> Rgb {
        let base = self.reflectance_rgb(cos, outside);
        let f0 = self.reflectance_rgb(1.0, 1.0);
        let rgb = film.reflectance_rgb(cos, outside, f0.map(ior_from_f0));
        Rgb::new(film.mix(base.x, rgb.x), film.mix(base.y, rgb.y), film.mix(base.z, rgb.z))
    }
}

/// η and k at `lambda` nm, linearly interpolated in `table`, constant beyond its ends
/// (spectra's unused slots ask at λ = 0).
#[must_use]
pub fn nk_at(table: &[[f32; 3]], lambda: f32) -> (f32, f32) {
    let i = table.partition_point(|s| s[0] <= lambda);
    if i == 0 {
        return (table[0][1], table[0][2]);
    }
    if i == table.len() {
        let last = table[i - 1];
        return (last[1], last[2]);
    }
    let ([l0, n0, k0], [l1, n1, k1]) = (table[i - 1], table[i]);
    let t = (lambda - l0) / (l1 - l0);
    (n0 + t * (n1 - n0), k0 + t * (k1 - k0))
}

/// The exact unpolarised Fresnel reflectance of a conductor of complex index η + i·k
/// relative to the incident medium, at incidence cosine `cos_theta` (the module's
/// equations, evaluated in f64 and rounded once). 1 for infinite η or k; 0 for η = 1,
/// k = 0 (no interface).
#[must_use]
pub fn fresnel_conductor(cos_theta: f32, eta: f32, k: f32) -> f32 {
    if eta.is_infinite() || k.is_infinite() {
        return 1.0;
    }
    if eta == 1.0 && k == 0.0 {
        return 0.0;
    }
    let (n, k) = (f64::from(eta), f64::from(k));
    let c = f64::from(cos_theta.clamp(0.0, 1.0));
    let c2 = c * c;
    let s2 = 1.0 - c2;
    let t0 = n * n - k * k - s2;
    let a2b2 = (t0 * t0 + 4.0 * n * n * k * k).sqrt();
    let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
    let (t1, t2) = (a2b2 + c2, 2.0 * a * c);
    let rs = (t1 - t2) / (t1 + t2);
    let (t3, t4) = (c2 * a2b2 + s2 * s2, t2 * s2);
    let rp = rs * (t3 - t4) / (t3 + t4);
    (0.5 * (rs + rp)) as f32
}

/// Optical constants of four metals at room temperature, (λ nm, η, k), the published
/// tables' own samples from just below 360 nm to just above 830 nm (as tabulated by
/// refractiveindex.info, converted from µm to nm):
///
/// * gold, silver, copper: P. B. Johnson, R. W. Christy, "Optical Constants of the
///   Noble Metals", Phys. Rev. B 6, 4370 (1972), Table I;
/// * aluminium: A. D. Rakić, "Algorithm for the determination of intrinsic optical
///   constants of metal films: application to aluminum", Appl. Opt. 34, 4755 (1995).
pub const PRESETS: &[(&str, NkTable)] =
    &[("gold", GOLD), ("silver", SILVER), ("copper", COPPER), ("aluminium", ALUMINIUM)];

/// Au, Johnson & Christy 1972.
const GOLD: NkTable = &[
    [354.2, 1.50, 1.866],
    [367.9, 1.48, 1.895],
    [381.5, 1.46, 1.933],
    [397.4, 1.47, 1.952],
    [413.3, 1.46, 1.958],
    [430.5, 1.45, 1.948],
    [450.9, 1.38, 1.914],
    [471.4, 1.31, 1.849],
    [495.9, 1.04, 1.833],
    [520.9, 0.62, 2.081],
    [548.6, 0.43, 2.455],
    [582.1, 0.29, 2.863],
    [616.8, 0.21, 3.272],
    [659.5, 0.14, 3.697],
    [704.5, 0.13, 4.103],
    [756.0, 0.14, 4.542],
    [821.1, 0.16, 5.083],
    [892.0, 0.17, 5.663],
];

/// Ag, Johnson & Christy 1972.
const SILVER: NkTable = &[
    [354.2, 0.10, 1.419],
    [367.9, 0.07, 1.657],
    [381.5, 0.05, 1.864],
    [397.4, 0.05, 2.070],
    [413.3, 0.05, 2.275],
    [430.5, 0.04, 2.462],
    [450.9, 0.04, 2.657],
    [471.4, 0.05, 2.869],
    [495.9, 0.05, 3.093],
    [520.9, 0.05, 3.324],
    [548.6, 0.06, 3.586],
    [582.1, 0.05, 3.858],
    [616.8, 0.06, 4.152],
    [659.5, 0.05, 4.483],
    [704.5, 0.04, 4.838],
    [756.0, 0.03, 5.242],
    [821.1, 0.04, 5.727],
    [892.0, 0.04, 6.312],
];

/// Cu, Johnson & Christy 1972.
const COPPER: NkTable = &[
    [354.2, 1.37, 1.916],
    [367.9, 1.36, 1.975],
    [381.5, 1.33, 2.045],
    [397.4, 1.32, 2.116],
    [413.3, 1.28, 2.207],
    [430.5, 1.25, 2.305],
    [450.9, 1.24, 2.397],
    [471.4, 1.25, 2.483],
    [495.9, 1.22, 2.564],
    [520.9, 1.18, 2.608],
    [548.6, 1.02, 2.577],
    [582.1, 0.70, 2.704],
    [616.8, 0.30, 3.205],
    [659.5, 0.22, 3.747],
    [704.5, 0.21, 4.205],
    [756.0, 0.24, 4.665],
    [821.1, 0.26, 5.180],
    [892.0, 0.30, 5.768],
];

/// Al, Rakić 1995.
const ALUMINIUM: NkTable = &[
    [326.28, 0.314_74, 3.9165],
    [364.66, 0.398_77, 4.3957],
    [413.28, 0.521_35, 5.0008],
    [442.80, 0.607_90, 5.3676],
    [476.87, 0.727_80, 5.7781],
    [516.60, 0.873_40, 6.2418],
    [563.57, 1.0728, 6.7839],
    [619.93, 1.3660, 7.4052],
    [652.25, 1.5724, 7.7354],
    [688.81, 1.8301, 8.0601],
    [729.32, 2.1606, 8.3565],
    [774.91, 2.6154, 8.4914],
    [794.78, 2.7675, 8.3866],
    [815.69, 2.7668, 8.2573],
    [837.74, 2.6945, 8.1878],
];

/// `[material.NAME] type = "conductor"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ConductorDef {
    preset: Option<Spanned<String>>,
    eta: Option<Spanned<Triple>>,
    k: Option<Spanned<Triple>>,
    tint: Option<Triple>,
    iridescence: Option<Spanned<FilmDef>>,
    emission: Option<Triple>,
    /// Whether the emission lights other surfaces.
    light: Option<Spanned<bool>>,
    texture: Option<Spanned<IgnoredAny>>,
    bump: Option<Spanned<TextureDef>>,
    normal_map: Option<Spanned<TextureDef>>,
}

/// Reads a conductor: `preset` ([`PRESETS`]), or `eta` (positive, finite) and `k`
/// (finite, not negative), not both; `tint` (white).
pub(super) fn from_params<'i>(d: ConductorDef, p: &impl Params<'i>) -> Result<(Model, Surface)> {
    p.no_texture(&d.texture)?;
    let mut conductor = match (&d.preset, &d.eta, &d.k) {
        (Some(name), None, None) => Conductor::preset(name.get_ref()).ok_or_else(|| {
            let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
            let message = format!("unknown preset `{}`, expected one of {}", name.get_ref(), names.join(", "));
            p.error(Some(name.span()), format!("{}: {message}", p.what("preset")))
        })?,
        (Some(_), Some(c), _) | (Some(_), None, Some(c)) => {
            return Err(p.error(Some(c.span()), format!("{}: give either `preset` or `eta` and `k`", p.what("preset"))));
        }
        (None, Some(eta), Some(k)) => {
            let (e, kv) = (eta.get_ref().0, k.get_ref().0);
            if !e.is_finite() || e.min_element() <= 0.0 {
                return Err(p.error(Some(eta.span()), format!("{} must be positive and finite", p.what("eta"))));
            }
            if !kv.is_finite() || kv.min_element() < 0.0 {
                return Err(p.error(Some(k.span()), format!("{} must be finite and not negative", p.what("k"))));
            }
            Conductor::rgb(e, kv)
        }
        (None, Some(c), None) | (None, None, Some(c)) => {
            return Err(p.error(Some(c.span()), format!("{}: give both `eta` and `k`", p.what("type"))));
        }
        (None, None, None) => {
            return Err(p.error(None, format!("{}: give a `preset` or `eta` and `k`", p.what("type"))));
        }
    };
    conductor.tint = p.color(d.tint, Rgb::ONE, "tint")?;
    if let Some(f) = &d.iridescence {
        conductor.film = p.film(f)?;
    }
    Ok((
        Model::Conductor(conductor),
        Surface { emission: d.emission, light: d.light, normal_map: d.normal_map, bump: d.bump },
    ))
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::shading::fresnel::{FresnelModel, fresnel_dielectric};
    use crate::shading::spectrum::{Spectrum, Wavelengths};
    use crate::shading::{IorStack, Normals};

    /// |a − b| in units in the last place of f32.
    fn ulps(a: f32, b: f32) -> u32 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
    }

    /// ((η − 1)² + k²)/((η + 1)² + k²), in f64, rounded once.
    fn closed_form(eta: f32, k: f32) -> f32 {
        let (n, k) = (f64::from(eta), f64::from(k));
        (((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k)) as f32
    }

    /// pbrt-v4's `FrComplex` in f64 complex arithmetic, written out (re, im).
    fn fr_complex(cos: f64, eta: f64, k: f64) -> f64 {
        type C = (f64, f64);
        let mul = |a: C, b: C| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let div = |a: C, b: C| {
            let d = b.0 * b.0 + b.1 * b.1;
            ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
        };
        let sqrt = |a: C| {
            let r = (a.0 * a.0 + a.1 * a.1).sqrt();
            let re = ((r + a.0) / 2.0).sqrt();
            let im = ((r - a.0) / 2.0).sqrt().copysign(a.1);
            (re, im)
        };
        let e = (eta, k);
        let sin2_t = div(((1.0 - cos * cos), 0.0), mul(e, e));
        let cos_t = sqrt((1.0 - sin2_t.0, -sin2_t.1));
        let ec = (eta * cos, k * cos);
        let r_parl = div((ec.0 - cos_t.0, ec.1 - cos_t.1), (ec.0 + cos_t.0, ec.1 + cos_t.1));
        let et = mul(e, cos_t);
        let r_perp = div((cos - et.0, -et.1), (cos + et.0, et.1));
        let norm = |a: C| a.0 * a.0 + a.1 * a.1;
        (norm(r_parl) + norm(r_perp)) / 2.0
    }

    const NK: [(f32, f32); 8] =
        [(0.13, 4.103), (0.05, 3.586), (1.02, 2.577), (1.366, 7.405), (1.5, 0.0), (0.5, 0.0), (1.0, 2.0), (3.0, 0.1)];

    #[test]
    fn normal_incidence_is_the_closed_form_within_one_ulp() {
        let presets = PRESETS.iter().flat_map(|(_, t)| t.iter().map(|s| (s[1], s[2])));
        for (eta, k) in NK.into_iter().chain(presets) {
            let (f, want) = (fresnel_conductor(1.0, eta, k), closed_form(eta, k));
            assert!(ulps(f, want) <= 1, "η = {eta}, k = {k}: {f} against {want}");
        }
    }

    #[test]
    fn grazing_incidence_reflects_everything_approached_monotonically() {
        for (eta, k) in NK {
            assert_eq!(fresnel_conductor(0.0, eta, k), 1.0, "η = {eta}, k = {k}");
            // Past the pseudo-Brewster minimum F rises to 1: over the last 3° strictly.
            let mut last = fresnel_conductor(0.05, eta, k);
            for i in (0..50).rev() {
                let f = fresnel_conductor(i as f32 / 1000.0, eta, k);
                assert!(f > last || f == 1.0, "η = {eta}, k = {k}, cosθ = {}: {f} after {last}", i as f32 / 1000.0);
                last = f;
            }
        }
        assert_eq!(fresnel_conductor(0.3, 1.0, 0.0), 0.0, "no interface");
        assert_eq!(fresnel_conductor(0.3, 1.0, f32::INFINITY), 1.0);
    }

    #[test]
    fn without_extinction_it_is_the_exact_dielectric_reflectance() {
        // fresnel_dielectric works in f32: within 10⁻⁶ absolute, total internal
        // reflection (η < 1) included, except within 0.01 of the critical cosine
        // √(1 − η²), where its cosθ₂ = √(1 − sin²θ₂) loses digits (F's slope in cosθ is
        // infinite there): within 2·10⁻⁵.
        for eta in [1.0f32 / 2.42, 1.0 / 1.5, 1.0 / 1.33, 1.33, 1.5, 2.42] {
            let critical: f32 = if eta < 1.0 { (1.0 - eta * eta).sqrt() } else { -1.0 };
            let mut worst = [0.0f32; 2];
            for i in 0..=10_000 {
                let cos = i as f32 / 10_000.0;
                let (c, d) = (fresnel_conductor(cos, eta, 0.0), fresnel_dielectric(cos, eta));
                let near = usize::from((cos - critical).abs() < 0.01);
                worst[near] = worst[near].max((c - d).abs());
            }
            println!("η = {eta}: |F_conductor − F_dielectric| up to {worst:?}");
            assert!(worst[0] <= 1e-6 && worst[1] <= 2e-5, "η = {eta}: {worst:?}");
        }
    }

    #[test]
    fn the_real_form_is_the_complex_fresnel_equations() {
        let mut rng = crate::geom::SplitMix64(11);
        for _ in 0..20_000 {
            let (eta, k) = (0.02 + 3.0 * rng.next_f32(), 8.0 * rng.next_f32());
            let cos = rng.next_f32();
            let want = fr_complex(f64::from(cos), f64::from(eta), f64::from(k));
            let f = fresnel_conductor(cos, eta, k);
            assert!((f64::from(f) - want).abs() < 1e-6, "η = {eta}, k = {k}, cosθ = {cos}: {f} against {want}");
        }
    }

    #[test]
    fn a_base_colour_is_the_reflectance_at_normal_incidence() {
        for i in 0..=1000 {
            let f0 = i as f32 / 1000.0;
            let c = Conductor::from_f0(Rgb::splat(f0));
            let f = c.reflectance_rgb(1.0, 1.0).x;
            assert!(ulps(f, f0) <= 4, "F₀ = {f0}: {f}");
            if f0 > 0.0 {
                assert_eq!(c.reflectance_rgb(0.0, 1.0).x, 1.0, "grazing, F₀ = {f0}");
            }
        }
        assert_eq!(Conductor::from_f0(Rgb::new(0.0, 1.0, 2.0)).reflectance_rgb(0.5, 1.0), Rgb::new(0.0, 1.0, 1.0));
    }

    #[test]
    fn presets_are_their_tables_at_the_rgb_wavelengths() {
        let gold = Conductor::preset("gold").unwrap();
        // 700 nm between 659.5 and 704.5 nm: η = 0.14 − 0.01·40.5/45.
        assert!((gold.eta.x - (0.14 - 0.01 * 40.5 / 45.0)).abs() < 1e-6);
        assert_eq!(nk_at(GOLD, 548.6), (0.43, 2.455));
        assert_eq!(nk_at(GOLD, 0.0), (1.50, 1.866), "below the table");
        assert_eq!(nk_at(GOLD, 1000.0), (0.17, 5.663), "above the table");
        let f = gold.reflectance_rgb(1.0, 1.0);
        assert!(f.x > f.y && f.y > f.z, "gold is yellow: {f}");
        assert!((f - Rgb::new(0.971, 0.775, 0.409)).abs().max_element() < 2e-3, "{f}");
        let copper = Conductor::preset("copper").unwrap().reflectance_rgb(1.0, 1.0);
        assert!(copper.x > copper.y && copper.y > copper.z, "{copper}");
        let silver = Conductor::preset("silver").unwrap().reflectance_rgb(1.0, 1.0);
        assert!(silver.min_element() > 0.97, "{silver}");
        assert_eq!(Conductor::preset("aluminum"), Conductor::preset("aluminium"));
        assert!(Conductor::preset("brass").is_none());
        for (name, t) in PRESETS {
            assert!(t.windows(2).all(|w| w[0][0] < w[1][0]), "{name}: λ increasing");
            assert!(t[0][0] < 360.0 && t[t.len() - 1][0] > 830.0, "{name} covers 360–830 nm");
        }
    }

    fn incident<'a>(d: Vec3, normals: &'a Normals, media: &'a IorStack) -> Incident<'a> {
        Incident { d, normals, media, material: 0, fresnel: FresnelModel::Exact, hero: false }
    }

    #[test]
    fn scatter_reflects_weighted_by_f_per_channel_and_per_wavelength() {
        let d = Vec3::new(0.6, -0.8, 0.0);
        let gold = Conductor { tint: Rgb::new(1.0, 0.5, 1.0), ..Conductor::preset("gold").unwrap() };
        let s = gold.scatter(&incident(d, &Normals::new(Vec3::Y, Vec3::Y, d), &IorStack::VACUUM), Rgb::splat(2.0), &());
        let lobe = s.lobes[0].unwrap();
        assert!((lobe.dir - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-7);
        assert_eq!(lobe.throughput, 2.0 * gold.reflectance_rgb(0.8, 1.0) * gold.tint);
        assert!(s.lobes[1].is_none() && !s.tir && !s.hero_split);
        // Spectral: F(λ) at each wavelength, from the table.
        let wl = Wavelengths::<4>::sample(4, 0.3);
        let plain = Conductor::preset("gold").unwrap();
        let s = plain.scatter(
            &incident(d, &Normals::new(Vec3::Y, Vec3::Y, d), &IorStack::VACUUM),
            Spectrum::splat(4, 1.0),
            &wl,
        );
        for (i, &l) in wl.lambdas().iter().enumerate() {
            let (eta, k) = nk_at(GOLD, l);
            assert_eq!(s.lobes[0].unwrap().throughput.values()[i], fresnel_conductor(0.8, eta, k), "λ = {l}");
        }
        // Under water the constants are relative to n = 1.33.
        let water = IorStack::VACUUM.entered(3, 1.33);
        let s = plain.scatter(&incident(-Vec3::Y, &Normals::new(Vec3::Y, Vec3::Y, -Vec3::Y), &water), Rgb::ONE, &());
        let want = Rgb::new(
            closed_form(plain.eta.x / 1.33, plain.k.x / 1.33),
            closed_form(plain.eta.y / 1.33, plain.k.y / 1.33),
            closed_form(plain.eta.z / 1.33, plain.k.z / 1.33),
        );
        assert!((s.lobes[0].unwrap().throughput - want).abs().max_element() < 1e-6);
    }
}
