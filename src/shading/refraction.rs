//! Mirror reflection and Snell's law in vector form (Rendering Algorithms, "Mirror
//! reflection", "Snell's law"; B. de Greve, "Reflections and Refractions in Ray
//! Tracing", 2006).
//!
//! Symbols: v the incident direction (unit, travelling toward the surface), n the unit
//! normal on v's side (v·n < 0), cosθ₁ = −v·n, and η = n₂/n₁ the relative index of
//! the side the ray enters (n₁ the side it comes from). The lecture writes the ratio
//! n₁/n₂ = 1/η.

use glam::Vec3;

/// The mirror direction r = d − 2(d·n)n (any side of n; `d` keeps its length).
#[inline]
#[must_use]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// sin²θ₂ = sin²θ₁/η² = (1 − cos²θ₁)/η², Snell's law n₁ sinθ₁ = n₂ sinθ₂ squared.
/// Total internal reflection exactly when this exceeds 1; [`refract`] and
/// [`super::fresnel`](mod@super::fresnel) both decide it here, so they agree at every float.
#[inline]
#[must_use]
pub fn sin2_theta_t(cos_theta_i: f32, eta: f32) -> f32 {
    (1.0 - cos_theta_i * cos_theta_i).max(0.0) / (eta * eta)
}

/// The refracted direction of the unit direction `v` at a surface with unit normal `n`
/// on `v`'s side (v·n ≤ 0), passing into a medium of relative index η = n₂/n₁.
///
/// r = (n₁/n₂)·v + ((n₁/n₂)·cosθ₁ − cosθ₂)·n, cosθ₁ = −v·n, cosθ₂ = √(1 − sin²θ₂)
/// (the lecture's vector form). `None` under total internal reflection (sin²θ₂ > 1,
/// i.e. θ₁ beyond the critical angle θ_c = arcsin(n₂/n₁)); η = 1 returns `v` exactly.
/// At sin²θ₂ = 1 exactly the result is tangent to the surface (θ₂ = π/2).
#[inline]
#[must_use]
pub fn refract(v: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    if eta == 1.0 {
        return Some(v);
    }
    let cos_theta_1 = (-v.dot(n)).clamp(0.0, 1.0);
    let sin2_theta_2 = sin2_theta_t(cos_theta_1, eta);
    if sin2_theta_2.is_nan() || sin2_theta_2 > 1.0 {
        return None;
    }
    let cos_theta_2 = (1.0 - sin2_theta_2).sqrt();
    let ratio = 1.0 / eta;
    Some((ratio * v + (ratio * cos_theta_1 - cos_theta_2) * n).normalize())
}

/// The critical angle θ_c = arcsin(n₂/n₁) = arcsin(η) for η < 1; `None` for η ≥ 1
/// (no total internal reflection entering a denser medium).
#[must_use]
pub fn critical_angle(eta: f32) -> Option<f32> {
    (eta < 1.0).then(|| eta.asin())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::SplitMix64;

    #[test]
    fn reflection_mirrors_about_the_normal() {
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        assert!((reflect(d, Vec3::Y) - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-7);
        assert_eq!(reflect(-Vec3::Y, Vec3::Y), Vec3::Y);
        assert_eq!(reflect(-Vec3::Y, -Vec3::Y), Vec3::Y, "either normal orientation");
    }

    #[test]
    fn refraction_obeys_snell_and_stays_in_plane() {
        let mut rng = SplitMix64(5);
        for _ in 0..1000 {
            let n = rng.unit_vector();
            let mut v = rng.unit_vector();
            if v.dot(n) > 0.0 {
                v = -v;
            }
            let (n1, n2) = (1.0 + rng.next_f32(), 1.0 + rng.next_f32());
            let eta = n2 / n1;
            let cos1 = -v.dot(n);
            let sin1 = (1.0 - cos1 * cos1).max(0.0).sqrt();
            match refract(v, n, eta) {
                Some(r) => {
                    assert!((r.length() - 1.0).abs() < 1e-5);
                    assert!(r.dot(n) <= 1e-6, "transmitted ray stays on the far side");
                    let sin2 = (1.0 - r.dot(n).powi(2)).max(0.0).sqrt();
                    assert!((n1 * sin1 - n2 * sin2).abs() < 1e-4, "n1 sin1 = n2 sin2");
                    // Coplanar with v and n.
                    assert!(r.dot(v.cross(n)).abs() < 1e-5);
                }
                None => assert!(n1 * sin1 > n2 * 0.99999, "TIR only past the critical angle"),
            }
        }
    }

    #[test]
    fn index_one_passes_straight_through() {
        let v = Vec3::new(0.3, -0.8, 0.2).normalize();
        assert_eq!(refract(v, Vec3::Y, 1.0), Some(v));
    }

    #[test]
    fn normal_incidence_does_not_bend() {
        assert_eq!(refract(-Vec3::Y, Vec3::Y, 1.5), Some(-Vec3::Y));
        assert_eq!(refract(-Vec3::Y, Vec3::Y, 1.0 / 1.5), Some(-Vec3::Y));
    }

    #[test]
    fn total_internal_reflection_at_the_critical_angle_and_one_ulp_around() {
        // Glass to air: η = 1/1.5, θ_c = arcsin(η).
        let eta = 1.0 / 1.5;
        let theta_c = critical_angle(eta).unwrap();
        assert!((theta_c.to_degrees() - 41.8103).abs() < 1e-3);
        assert_eq!(critical_angle(1.5), None);
        // cosθ at the boundary, found where sin²θ₂ crosses 1 in f32.
        let mut cos_c = theta_c.cos();
        while sin2_theta_t(cos_c, eta) > 1.0 {
            cos_c = crate::geom::float::next_float_up(cos_c);
        }
        while sin2_theta_t(crate::geom::float::next_float_down(cos_c), eta) <= 1.0 {
            cos_c = crate::geom::float::next_float_down(cos_c);
        }
        let dir = |cos: f32| Vec3::new((1.0 - cos * cos).sqrt(), -cos, 0.0);
        // At the boundary: refracts, grazing the surface.
        let r = refract(dir(cos_c), Vec3::Y, eta).expect("not yet TIR at the last float");
        assert!(r.y.abs() < 1e-3 && r.x > 0.999);
        // One ulp further from the normal: TIR.
        assert_eq!(refract(dir(crate::geom::float::next_float_down(cos_c)), Vec3::Y, eta), None);
        // One ulp closer to the normal: refracts.
        assert!(refract(dir(crate::geom::float::next_float_up(cos_c)), Vec3::Y, eta).is_some());
    }

    #[test]
    fn grazing_incidence_into_denser_medium_refracts_at_the_critical_angle() {
        let r = refract(Vec3::X, Vec3::Y, 1.5).unwrap();
        let sin2 = (1.0 - r.y * r.y).sqrt();
        assert!((sin2 - 1.0 / 1.5).abs() < 1e-6, "sinθ₂ = n₁/n₂ at θ₁ = 90°");
    }
}
