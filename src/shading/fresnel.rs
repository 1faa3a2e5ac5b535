//! Fresnel reflectance of a dielectric interface: the fraction F of light reflected,
//! 1 − F transmitted (Rendering Algorithms, "Fresnel equations", "Schlick's
//! approximation").
//!
//! Symbols as in [`super::refraction`]: cosθ₁ = −v·n ≥ 0 on the incident side,
//! η = n₂/n₁, cosθ₂ from Snell's law.

use std::fmt;

use super::refraction::sin2_theta_t;

/// Fresnel reflectance of dielectrics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FresnelModel {
    /// The exact unpolarized dielectric equations.
    #[default]
    Exact,
    /// Schlick's approximation F = f + (1 − f)(1 − cosθ)⁵.
    Schlick,
}

impl FresnelModel {
    /// The model's name in scene files and on the command line (read back by its
    /// `FromStr`, in `scene::settings`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            FresnelModel::Exact => "exact",
            FresnelModel::Schlick => "schlick",
        }
    }
}

impl fmt::Display for FresnelModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Exact unpolarized dielectric Fresnel reflectance (Whitted 1980; M. Pharr, W. Jakob,
/// G. Humphreys, "Physically Based Rendering", 4th ed., §9.3, `FrDielectric`):
///
/// F = (r_∥² + r_⊥²)/2, r_∥ = (η cosθ₁ − cosθ₂)/(η cosθ₁ + cosθ₂),
/// r_⊥ = (cosθ₁ − η cosθ₂)/(cosθ₁ + η cosθ₂).
///
/// Returns 1 under total internal reflection (sin²θ₂ > 1) and at grazing incidence
/// (cosθ₁ = 0), 0 exactly for η = 1, and 1 for η = ∞ (a perfect reflector). At normal
/// incidence F = ((η − 1)/(η + 1))².
#[inline]
#[must_use]
pub fn fresnel_dielectric(cos_theta_1: f32, eta: f32) -> f32 {
    if eta == 1.0 {
        return 0.0;
    }
    if eta.is_infinite() {
        return 1.0;
    }
    let cos_theta_1 = cos_theta_1.clamp(0.0, 1.0);
    let sin2_theta_2 = sin2_theta_t(cos_theta_1, eta);
    if sin2_theta_2.is_nan() || sin2_theta_2 >= 1.0 || cos_theta_1 == 0.0 {
        return 1.0;
    }
    let cos_theta_2 = (1.0 - sin2_theta_2).sqrt();
    let r_parl = (eta * cos_theta_1 - cos_theta_2) / (eta * cos_theta_1 + cos_theta_2);
    let r_perp = (cos_theta_1 - eta * cos_theta_2) / (cos_theta_1 + eta * cos_theta_2);
    (r_parl * r_parl + r_perp * r_perp) / 2.0
}

/// Exact unpolarized Fresnel transmittance from the transmission amplitudes (E. Hecht,
/// "Optics", 5th ed., §4.6): T = (η cosθ₂/cosθ₁)·(t_∥² + t_⊥²)/2 with
/// t_∥ = 2cosθ₁/(η cosθ₁ + cosθ₂), t_⊥ = 2cosθ₁/(cosθ₁ + η cosθ₂); the factor is the
/// ratio of beam cross-sections and impedances. Energy conservation makes it
/// 1 − [`fresnel_dielectric`]; computed independently here so that tests can check it.
#[must_use]
pub fn fresnel_transmittance(cos_theta_1: f32, eta: f32) -> f32 {
    if eta == 1.0 {
        return 1.0;
    }
    let cos_theta_1 = cos_theta_1.clamp(0.0, 1.0);
    let sin2_theta_2 = sin2_theta_t(cos_theta_1, eta);
    if eta.is_infinite() || sin2_theta_2.is_nan() || sin2_theta_2 >= 1.0 || cos_theta_1 == 0.0 {
        return 0.0;
    }
    let cos_theta_2 = (1.0 - sin2_theta_2).sqrt();
    let t_parl = 2.0 * cos_theta_1 / (eta * cos_theta_1 + cos_theta_2);
    let t_perp = 2.0 * cos_theta_1 / (cos_theta_1 + eta * cos_theta_2);
    eta * cos_theta_2 / cos_theta_1 * (t_parl * t_parl + t_perp * t_perp) / 2.0
}

/// Reflectance at normal incidence f = ((1 − n₁/n₂)/(1 + n₁/n₂))² = ((η − 1)/(η + 1))²
/// (the lecture's f, written with η = n₂/n₁ so that it rounds exactly as the exact
/// equations do at cosθ₁ = 1).
#[inline]
#[must_use]
pub fn normal_reflectance(eta: f32) -> f32 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// Schlick's approximation (C. Schlick, "An Inexpensive BRDF Model for Physically-based
/// Rendering", Computer Graphics Forum 13(3), 1994; the lecture's form):
/// F = f + (1 − f)(1 − cosθ)⁵, f = ((η − 1)/(η + 1))².
///
/// cosθ is the cosine on the less dense side: cosθ₁ entering a denser medium (η ≥ 1),
/// cosθ₂ leaving one (η < 1), where the lecture's v·n alone would miss total internal
/// reflection; then F = 1 past the critical angle (de Greve 2006, "Schlick's
/// approximation"). η = 1 gives 0 exactly, η = ∞ gives 1.
#[inline]
#[must_use]
pub fn fresnel_schlick(cos_theta_1: f32, eta: f32) -> f32 {
    if eta == 1.0 {
        return 0.0;
    }
    if eta.is_infinite() {
        return 1.0;
    }
    let cos_theta_1 = cos_theta_1.clamp(0.0, 1.0);
    let cos = if eta >= 1.0 {
        cos_theta_1
    } else {
        let sin2_theta_2 = sin2_theta_t(cos_theta_1, eta);
        if sin2_theta_2.is_nan() || sin2_theta_2 >= 1.0 {
            return 1.0;
        }
        (1.0 - sin2_theta_2).sqrt()
    };
    let f = normal_reflectance(eta);
    let m = 1.0 - cos;
    f + (1.0 - f) * (m * m) * (m * m) * m
}

/// F by the chosen model: [`fresnel_dielectric`] or [`fresnel_schlick`].
#[inline]
#[must_use]
pub fn fresnel(model: FresnelModel, cos_theta_1: f32, eta: f32) -> f32 {
    match model {
        FresnelModel::Exact => fresnel_dielectric(cos_theta_1, eta),
        FresnelModel::Schlick => fresnel_schlick(cos_theta_1, eta),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::float::{next_float_down, next_float_up};
    use crate::shading::refraction::refract;
    use glam::Vec3;

    const ETAS: [f32; 6] = [1.0 / 2.42, 1.0 / 1.5, 1.0 / 1.33, 1.33, 1.5, 2.42];

    #[test]
    fn normal_incidence_is_exact_for_both_models() {
        for eta in [1.33f32, 1.5, 2.42, 1.0 / 1.5, 1.0 / 1.33] {
            let f = ((eta - 1.0) / (eta + 1.0)) * ((eta - 1.0) / (eta + 1.0));
            assert_eq!(fresnel_dielectric(1.0, eta), f, "η = {eta}");
            assert_eq!(fresnel_schlick(1.0, eta), f, "η = {eta}");
        }
        assert!((normal_reflectance(1.5) - 0.04).abs() < 1e-8);
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-8);
    }

    #[test]
    fn reflectance_plus_transmittance_is_one() {
        for eta in ETAS {
            for i in 0..=1000 {
                let cos = i as f32 / 1000.0;
                let (r, t) = (fresnel_dielectric(cos, eta), fresnel_transmittance(cos, eta));
                assert!((r + t - 1.0).abs() < 2e-6, "η = {eta}, cosθ = {cos}: R = {r}, T = {t}");
                assert!((0.0..=1.0).contains(&r));
            }
        }
    }

    #[test]
    fn index_one_reflects_nothing_and_infinity_everything() {
        for cos in [0.0, 0.3, 1.0] {
            assert_eq!(fresnel_dielectric(cos, 1.0), 0.0);
            assert_eq!(fresnel_schlick(cos, 1.0), 0.0);
            assert_eq!(fresnel_transmittance(cos, 1.0), 1.0);
            assert_eq!(fresnel_dielectric(cos, f32::INFINITY), 1.0);
            assert_eq!(fresnel_schlick(cos, f32::INFINITY), 1.0);
        }
    }

    #[test]
    fn grazing_incidence_reflects_everything() {
        for eta in ETAS {
            if eta != 1.0 {
                assert_eq!(fresnel_dielectric(0.0, eta), 1.0, "η = {eta}");
                assert_eq!(fresnel_schlick(0.0, eta), 1.0, "η = {eta}");
            }
        }
    }

    #[test]
    fn fresnel_and_refract_agree_on_tir_at_every_float_near_the_critical_angle() {
        let eta: f32 = 1.0 / 1.5;
        let mut cos = (1.0 - eta * eta).sqrt();
        for _ in 0..16 {
            cos = next_float_down(cos);
        }
        for _ in 0..32 {
            let v = Vec3::new((1.0 - cos * cos).sqrt(), -cos, 0.0);
            let tir = refract(v, Vec3::Y, eta).is_none();
            let f = fresnel_dielectric(cos, eta);
            if tir {
                assert_eq!(f, 1.0, "TIR at cosθ = {cos}");
                assert_eq!(fresnel_schlick(cos, eta), 1.0);
            } else {
                assert!(f <= 1.0 && (f + fresnel_transmittance(cos, eta) - 1.0).abs() < 1e-5);
            }
            cos = next_float_up(cos);
        }
    }

    #[test]
    fn tir_is_total_beyond_the_critical_angle() {
        let eta: f32 = 1.0 / 1.5;
        let cos_c = (1.0 - eta * eta).sqrt();
        for cos in [0.0, 0.2, 0.5, cos_c * 0.999] {
            assert_eq!(fresnel_dielectric(cos, eta), 1.0);
            assert_eq!(fresnel_schlick(cos, eta), 1.0);
        }
        assert!(fresnel_dielectric(cos_c * 1.001, eta) < 1.0);
    }

    #[test]
    fn schlick_tracks_exact_fresnel() {
        // Schlick's error is largest near grazing incidence and, leaving a dense medium,
        // just inside the critical angle: up to ~6% absolute for water and glass, ~7.6%
        // for diamond (η = 2.42). Within 45° of the normal on the less dense side it
        // stays under 1% for water and glass (glass at 45°: exact 0.0503, Schlick 0.0421).
        for eta in ETAS {
            let mut worst: f32 = 0.0;
            for i in 0..=200 {
                let cos = i as f32 / 200.0;
                worst = worst.max((fresnel_dielectric(cos, eta) - fresnel_schlick(cos, eta)).abs());
            }
            assert!(worst < 0.08, "η = {eta}: |exact − Schlick| up to {worst}");
        }
        for eta in [1.33f32, 1.5] {
            for i in 142..=200 {
                let cos = i as f32 / 200.0;
                let err = (fresnel_dielectric(cos, eta) - fresnel_schlick(cos, eta)).abs();
                assert!(err < 0.01, "η = {eta}, cosθ = {cos}: error {err}");
            }
        }
    }

    #[test]
    fn reflectance_is_monotonic_in_angle() {
        for eta in ETAS {
            let mut last = 2.0;
            for i in 0..=100 {
                let f = fresnel_dielectric(i as f32 / 100.0, eta);
                assert!(f <= last + 1e-6, "η = {eta}");
                last = f;
            }
        }
    }
}
