//! Thin-film interference: a dielectric film of index n₂ and thickness d (nm) on a
//! dielectric or a conductor (glTF `KHR_materials_iridescence`: soap films, oil on
//! water, coated lenses, tempered steel, beetle shells).
//!
//! Light reflected at the film's top and light that crosses the film, reflects at the
//! base and crosses back interfere. Summed over every number of round trips (the Airy
//! summation), the stack's amplitude reflection coefficient is, per polarisation,
//!
//! r = (r₁₂ + r₂₃·e^{iδ}) / (1 + r₁₂·r₂₃·e^{iδ}), δ = 4π·d·q₂/λ,
//!
//! with q_j = n_j·cosθ_j = √(n_j² − n₁²sin²θ₁) and the Fresnel amplitude coefficients
//! of interface i → j, r_ij = (q_i − q_j)/(q_i + q_j) (s) and
//! (n_j²q_i − n_i²q_j)/(n_j²q_i + n_i²q_j) (p); R = (|r_s|² + |r_p|²)/2 (M. Born,
//! E. Wolf, "Principles of Optics", 7th ed., §1.6.4; L. Belcour, P. Barla, "A Practical
//! Extension to Microfacet Theory for the Modeling of Varying Iridescence", ACM TOG
//! 36(4), 2017, eq. 3).
//!
//! [`airy_reflectance`] evaluates it in complex f64 arithmetic, which covers every case
//! exactly: a conductor base (n₃ = η + ik), an evanescent wave in the film (q₂
//! imaginary: frustrated total reflection), total internal reflection at the base
//! (|r₂₃| = 1). A film of zero thickness is no film (r = r₁₃). The film absorbs
//! nothing, so it reflects the same from either side and a dielectric under it
//! transmits 1 − R; it does not change where the light goes, only how much of it.
//!
//! * Spectral transport evaluates R at each sampled wavelength.
//! * RGB transport uses the extension's own RGB evaluation ([`spec_rgb`]): Schlick's
//!   approximation at both interfaces, phases 0 or π, and the first three terms of the
//!   sum integrated analytically against Gaussian fits of the CIE matching functions
//!   (Belcour & Barla §4), in linear Rec. 709. `snell tradeoff` measures its error;
//!   `spectral = "auto"` renders iridescent materials spectrally.
//!
//! A film of strength `factor` f < 1 mixes: F = F_base + f·(F_film − F_base), the
//! extension's `mix`.

use std::f64::consts::PI;

use num_complex::Complex64;

use super::texture::TextureRef;
use crate::color::Rgb;

/// A thin dielectric film on a material's surface.
#[derive(Clone, Debug, PartialEq)]
pub struct ThinFilm {
    /// Thickness (nm); with a thickness texture, the thickness where it reads 1 (glTF
    /// `iridescenceThicknessMaximum`).
    pub thickness: f32,
    /// Thickness (nm) where the thickness texture reads 0 (glTF
    /// `iridescenceThicknessMinimum`).
    pub thickness_min: f32,
    /// The film's index of refraction (glTF `iridescenceIor`).
    pub ior: f32,
    /// Strength in [0, 1] (glTF `iridescenceFactor`).
    pub factor: f32,
    /// Thickness between `thickness_min` and `thickness` from its green channel (linear).
    pub thickness_texture: Option<TextureRef>,
    /// Multiplies `factor` by its red channel (linear).
    pub factor_texture: Option<TextureRef>,
}

/// What the film lies on, on the far side from the incident light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Substrate {
    /// A dielectric (or the medium beyond the film) of this index.
    Dielectric(f32),
    /// A conductor of complex index η + i·k.
    Conductor {
        /// Real part η.
        eta: f32,
        /// Extinction coefficient k.
        k: f32,
    },
}

impl ThinFilm {
    /// A film of `thickness` nm and index `ior` at full strength, untextured.
    #[must_use]
    pub fn new(thickness: f32, ior: f32) -> Self {
        ThinFilm {
            thickness,
            thickness_min: thickness,
            ior,
            factor: 1.0,
            thickness_texture: None,
            factor_texture: None,
        }
    }

    /// True when the film changes nothing wherever it is: no strength, or no thickness
    /// anywhere (then F is the base's own, bit for bit).
    #[must_use]
    pub fn is_inert(&self) -> bool {
        let no_thickness = self.thickness == 0.0 && (self.thickness_texture.is_none() || self.thickness_min == 0.0);
        (self.factor == 0.0) || no_thickness
    }

    /// Its textures.
    pub fn textures(&self) -> impl Iterator<Item = &TextureRef> {
        [self.thickness_texture.as_ref(), self.factor_texture.as_ref()].into_iter().flatten()
    }

    /// The film at a hit where its thickness texture reads `green` and its strength
    /// texture `red` (each `None` when the film has no such texture): untextured.
    #[must_use]
    pub fn at_texel(&self, green: Option<f32>, red: Option<f32>) -> ThinFilm {
        let thickness = green.map_or(self.thickness, |g| {
            let g = g.clamp(0.0, 1.0);
            self.thickness_min + g * (self.thickness - self.thickness_min)
        });
        let factor = red.map_or(self.factor, |r| self.factor * r.clamp(0.0, 1.0));
        ThinFilm { thickness, thickness_min: thickness, factor, thickness_texture: None, factor_texture: None, ..*self }
    }

    /// True when F is the base's alone at this (untextured) film: zero strength or
    /// zero thickness.
    #[inline]
    #[must_use]
    pub fn is_off(&self) -> bool {
        self.factor == 0.0 || self.thickness == 0.0
    }

    /// F_base mixed with the film's `film` reflectance by the strength.
    #[inline]
    #[must_use]
    pub fn mix(&self, base: f32, film: f32) -> f32 {
        if self.factor == 1.0 { film } else { base + self.factor * (film - base) }
    }

    /// The film's reflectance at `lambda` nm for light arriving at incidence cosine
    /// `cos_theta_1` from a medium of index `n1`, over `base` ([`airy_reflectance`]).
    /// 0 at a non-positive wavelength (a spectrum's unused slots).
    #[must_use]
    pub fn reflectance(&self, cos_theta_1: f32, n1: f32, base: Substrate, lambda: f32) -> f32 {
        at_wavelength(&self.stack(cos_theta_1, n1, base), lambda)
    }

    /// The film's [`Stack`] at one incidence over `base`, for reflectances at many
    /// wavelengths ([`at_wavelength`]).
    #[must_use]
    pub fn stack(&self, cos_theta_1: f32, n1: f32, base: Substrate) -> Stack {
        let n3 = match base {
            Substrate::Dielectric(n) => Complex64::new(f64::from(n), 0.0),
            Substrate::Conductor { eta, k } => Complex64::new(f64::from(eta), f64::from(k)),
        };
        Stack::new(f64::from(cos_theta_1), f64::from(n1), f64::from(self.ior), n3, f64::from(self.thickness))
    }

    /// The film's reflectance in RGB ([`spec_rgb`]) from a medium of index `n1` over
    /// a base of index `base_ior` per channel.
    #[must_use]
    pub fn reflectance_rgb(&self, cos_theta_1: f32, n1: f32, base_ior: Rgb) -> Rgb {
        spec_rgb(cos_theta_1, n1, self.ior, base_ior, self.thickness)
    }
}

/// The reflectance of a film of index `n2` and thickness `d` nm between a medium of
/// index `n1`, from which light arrives at incidence cosine `cos_theta_1`, and a base of
/// complex index `n3`, at wavelength `lambda` nm: the Airy summation of the module's
/// documentation, unpolarised. 1 at grazing incidence and over a base of infinite
/// index (a perfect reflector).
#[must_use]
pub fn airy_reflectance(cos_theta_1: f64, n1: f64, n2: f64, n3: Complex64, d: f64, lambda: f64) -> f64 {
    Stack::new(cos_theta_1, n1, n2, n3, d).reflectance(lambda)
}

/// The film's stack at one incidence, ready for any wavelength: the Fresnel amplitude
/// coefficients of both interfaces, for s and p, and the phase's factor, computed
/// once; each wavelength then costs one complex exponential and two divisions
/// ([`Stack::reflectance`]).
#[derive(Clone, Copy, Debug)]
pub struct Stack {
    /// (r₁₂, r₂₃) for s, then p; `None` where R is 1 at every wavelength.
    r: Option<[(Complex64, Complex64); 2]>,
    /// i·4π·d·q₂: the phase is e^{this/λ}.
    phase: Complex64,
}

impl Stack {
    /// The stack of a film of index `n2` and thickness `d` nm between `n1`, at
    /// incidence cosine `cos_theta_1`, and a base of complex index `n3`.
    #[must_use]
    pub fn new(cos_theta_1: f64, n1: f64, n2: f64, n3: Complex64, d: f64) -> Self {
        let c1 = cos_theta_1.clamp(0.0, 1.0);
        if c1 == 0.0 || !n3.is_finite() {
            return Stack { r: None, phase: Complex64::ZERO };
        }
        // (n₁ sinθ₁)², the invariant of Snell's law.
        let beta = n1 * n1 * (1.0 - c1 * c1);
        // n·cosθ in a medium of index n: the root with Im ≥ 0 (a wave that decays).
        let q = |n: Complex64| {
            let z = (n * n - beta).sqrt();
            if z.im < 0.0 { -z } else { z }
        };
        let (m1, m2) = (Complex64::new(n1, 0.0), Complex64::new(n2, 0.0));
        let (q1, q2, q3) = (Complex64::new(n1 * c1, 0.0), q(m2), q(n3));
        let s = |qi: Complex64, qj: Complex64| (qi - qj) / (qi + qj);
        let p = |ni: Complex64, qi: Complex64, nj: Complex64, qj: Complex64| {
            let (a, b) = (nj * nj * qi, ni * ni * qj);
            (a - b) / (a + b)
        };
        let r = [(s(q1, q2), s(q2, q3)), (p(m1, q1, m2, q2), p(m2, q2, n3, q3))];
        Stack { r: Some(r), phase: Complex64::i() * (4.0 * PI * d) * q2 }
    }

    /// R at `lambda` nm (positive).
    #[must_use]
    pub fn reflectance(&self, lambda: f64) -> f64 {
        let Some([(s12, s23), (p12, p23)]) = self.r else { return 1.0 };
        let e = (self.phase / lambda).exp();
        // |r|² = |r₁₂ + x|²/|1 + r₁₂x|², x = r₂₃e^{iδ}: no complex division.
        let airy = |r12: Complex64, r23: Complex64| {
            let x = r23 * e;
            (r12 + x).norm_sqr() / (1.0 + r12 * x).norm_sqr()
        };
        (0.5 * (airy(s12, s23) + airy(p12, p23))).clamp(0.0, 1.0)
    }
}

/// The film's reflectance in `stack` at `lambda` nm, rounded to f32; 0 at a
/// non-positive wavelength (a spectrum's unused slots).
#[inline]
#[must_use]
pub fn at_wavelength(stack: &Stack, lambda: f32) -> f32 {
    if lambda.is_nan() || lambda <= 0.0 {
        return 0.0;
    }
    stack.reflectance(f64::from(lambda)) as f32
}

/// The index of a dielectric whose normal-incidence reflectance from vacuum is `f0`,
/// (1 + √F₀)/(1 − √F₀), with the extension's guard F₀ + 10⁻⁴ (so that F₀ = 1 stays
/// finite): how its RGB evaluation reads a metal's base colour.
#[must_use]
pub fn ior_from_f0(f0: f32) -> f32 {
    let s = (f0.clamp(0.0, 1.0) + 1e-4).sqrt();
    (1.0 + s) / (1.0 - s)
}

/// The glTF extension's RGB evaluation of the film's reflectance (`KHR_materials_iridescence`,
/// "Iridescence Fresnel"; Belcour & Barla's analytic spectral integration): light
/// arriving at `cos_theta_1` from index `n1` on a film of index `n2` and thickness `d`
/// nm over a base of index `base` per channel, in linear Rec. 709.
#[must_use]
pub fn spec_rgb(cos_theta_1: f32, n1: f32, n2: f32, base: Rgb, d: f32) -> Rgb {
    use std::f32::consts::PI;
    let sq = |x: f32| x * x;
    let schlick = |f0: f32, c: f32| f0 + (1.0 - f0) * (1.0 - c.clamp(0.0, 1.0)).powi(5);
    let c1 = cos_theta_1.clamp(0.0, 1.0);
    // The film's index goes to the outside's as the thickness goes to 0.
    let t = (d / 0.03).clamp(0.0, 1.0);
    let n2 = n1 + (n2 - n1) * (t * t * (3.0 - 2.0 * t));
    let cos2_sq = 1.0 - sq(n1 / n2) * (1.0 - sq(c1));
    if cos2_sq < 0.0 {
        return Rgb::ONE;
    }
    let c2 = cos2_sq.sqrt();
    let r12 = schlick(sq((n2 - n1) / (n2 + n1)), c1);
    let t121 = 1.0 - r12;
    let phi12 = if n2 < n1 { PI } else { 0.0 };
    let phi21 = PI - phi12;
    let channel = |b: f32| {
        let r23 = schlick(sq((b - n2) / (b + n2)), c2);
        let phi23 = if b < n2 { PI } else { 0.0 };
        (r23, phi21 + phi23)
    };
    let [(r23r, phr), (r23g, phg), (r23b, phb)] = [channel(base.x), channel(base.y), channel(base.z)];
    let r23 = Rgb::new(r23r, r23g, r23b);
    let phi = Rgb::new(phr, phg, phb);
    let opd = 2.0 * n2 * d * c2;
    let r123 = (r12 * r23).clamp(Rgb::splat(1e-5), Rgb::splat(0.9999));
    let rs = sq(t121) * r23 / (Rgb::ONE - r123);
    let mut i = r12 + rs;
    let mut cm = rs - Rgb::splat(t121);
    for m in 1..=2 {
        let m = m as f32;
        cm *= r123.powf(0.5);
        i += cm * 2.0 * sensitivity(m * opd, m * phi);
    }
    i.max(Rgb::ZERO)
}

/// The extension's `evalSensitivity`: the Fourier transform of the CIE 1931 matching
/// functions (Gaussian fits) at the optical path difference `opd` nm with phase
/// `shift` per XYZ component, in linear Rec. 709.
fn sensitivity(opd: f32, shift: Rgb) -> Rgb {
    let phase = 2.0 * std::f32::consts::PI * opd * 1e-9;
    let val = [5.4856e-13f32, 4.4201e-13, 5.2481e-13];
    let pos = [1.6810e6f32, 1.7953e6, 2.2084e6];
    let var = [4.3278e9f32, 9.3046e9, 6.6121e9];
    let tau = 2.0 * std::f32::consts::PI;
    let shift = shift.to_array();
    let mut xyz = [0.0f32; 3];
    for c in 0..3 {
        xyz[c] = val[c] * (tau * var[c]).sqrt() * (pos[c] * phase + shift[c]).cos() * (-phase * phase * var[c]).exp();
    }
    xyz[0] += 9.7470e-14
        * (tau * 4.5282e9f32).sqrt()
        * (2.2399e6 * phase + shift[0]).cos()
        * (-4.5282e9 * phase * phase).exp();
    let [x, y, z] = xyz.map(|v| v / 1.0685e-7);
    Rgb::new(
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266 * x + 1.876_010_8 * y + 0.041_556 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::fresnel::fresnel_dielectric;
    use crate::shading::material::conductor::fresnel_conductor;

    #[test]
    fn a_film_of_zero_thickness_is_the_bare_interface() {
        // r = (r₁₂ + r₂₃)/(1 + r₁₂r₂₃) = r₁₃ for any film index, at every angle.
        for &(n1, n3) in &[(1.0f32, 1.5f32), (1.5, 1.0), (1.0, 2.42), (1.33, 1.5)] {
            for &n2 in &[1.0f64, 1.3, 1.8, 2.5] {
                for i in 0..=20 {
                    let c = i as f64 / 20.0;
                    let r = airy_reflectance(c, f64::from(n1), n2, Complex64::new(f64::from(n3), 0.0), 0.0, 550.0);
                    let f = fresnel_dielectric(c as f32, n3 / n1);
                    assert!((r - f64::from(f)).abs() < 2e-6, "n1 {n1}, n2 {n2}, n3 {n3}, cos {c}: {r} vs {f}");
                }
            }
        }
        // Over gold's index at 550 nm.
        let (eta, k) = (0.43f32, 2.455f32);
        for i in 1..=10 {
            let c = i as f64 / 10.0;
            let r = airy_reflectance(c, 1.0, 1.6, Complex64::new(f64::from(eta), f64::from(k)), 0.0, 550.0);
            let f = fresnel_conductor(c as f32, eta, k);
            assert!((r - f64::from(f)).abs() < 2e-6, "cos {c}: {r} vs {f}");
        }
    }

    #[test]
    fn a_quarter_wave_film_of_index_root_n_cancels_normal_reflection() {
        let n = 1.52f64;
        let n2 = n.sqrt();
        let lambda = 550.0;
        let d = lambda / (4.0 * n2);
        let r = airy_reflectance(1.0, 1.0, n2, Complex64::new(n, 0.0), d, lambda);
        assert!(r < 1e-12, "R = {r}");
        // Off its design wavelength it reflects, less than the bare glass's 4.3%.
        let r = airy_reflectance(1.0, 1.0, n2, Complex64::new(n, 0.0), d, 450.0);
        assert!(r > 1e-4 && r < 0.0426, "R(450) = {r}");
    }

    #[test]
    fn past_the_critical_angle_everything_reflects_and_a_thin_gap_tunnels() {
        // Glass (1.5) to air through a film of 1.3: total reflection when no wave can
        // propagate in the air, whatever the film does.
        let c = 0.5f64; // sinθ = 0.866, n sinθ = 1.3: past air's and at the film's.
        let r = airy_reflectance(c, 1.5, 1.3, Complex64::new(1.0, 0.0), 200.0, 550.0);
        assert!((r - 1.0).abs() < 1e-12, "{r}");
        // Glass to glass through a gap of 1.0 past its critical angle: a gap much
        // thinner than the wavelength lets light through (frustrated total reflection),
        // a thick one does not.
        let c = 0.6f64; // n sinθ = 1.2 > 1
        let thin = airy_reflectance(c, 1.5, 1.0, Complex64::new(1.5, 0.0), 5.0, 550.0);
        let thick = airy_reflectance(c, 1.5, 1.0, Complex64::new(1.5, 0.0), 5000.0, 550.0);
        assert!(thin < 0.05, "thin gap: R = {thin}");
        assert!((thick - 1.0).abs() < 1e-9, "thick gap: R = {thick}");
    }

    #[test]
    fn the_rgb_evaluation_has_no_film_at_zero_thickness_and_colours_a_thick_one() {
        // d → 0: the film's index becomes the outside's, R₁₂ = 0, and F would be the
        // base's 0.04 but for the extension's clamp R₁₂R₂₃ ≥ 10⁻⁵, which leaves a term
        // √10⁻⁵·(1 − R₂₃)·2S₁ ≈ 0.006: F = (0.0473, 0.0457, 0.0455). The materials
        // skip a film of no thickness, so this residue never shows.
        let f = spec_rgb(1.0, 1.0, 1.3, Rgb::splat(1.5), 0.0);
        assert!(f.min_element() > 0.045 && f.max_element() < 0.048, "{f}");
        // A 300-nm film of 1.3 on 1.5 at normal incidence is coloured: its channels
        // differ by more than a few percent of the mean.
        let f = spec_rgb(1.0, 1.0, 1.3, Rgb::splat(1.5), 300.0);
        assert!(f.max_element() - f.min_element() > 0.01, "{f}");
        assert!(f.min_element() >= 0.0);
    }

    #[test]
    fn textures_set_thickness_and_strength() {
        let film = ThinFilm { thickness_min: 100.0, ..ThinFilm::new(400.0, 1.3) };
        let t = film.at_texel(Some(0.5), Some(0.25));
        assert_eq!((t.thickness, t.factor), (250.0, 0.25));
        assert_eq!(film.at_texel(Some(2.0), None).thickness, 400.0, "clamped to [0, 1]");
        assert_eq!(film.mix(0.04, 0.5), 0.5);
        assert_eq!(ThinFilm { factor: 0.5, ..film }.mix(0.0, 1.0), 0.5);
    }
}
