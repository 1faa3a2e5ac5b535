//! Index of refraction n(λ) of the [`Ior`] models.
//!
//! RGB rendering evaluates every dispersive IOR at [`RGB_WAVELENGTH_NM`] (the sodium D
//! line, where glass catalogues quote "n_D"); spectral rendering evaluates it per
//! wavelength.

use crate::scene::material::Ior;

/// The wavelength RGB rendering evaluates IORs at: the sodium D line, 589.3 nm.
pub const RGB_WAVELENGTH_NM: f32 = 589.3;

/// The helium d line, 587.56 nm, where n_d and the Abbe number are defined.
pub const D_LINE_NM: f32 = 587.56;
/// The hydrogen F line, 486.13 nm.
pub const F_LINE_NM: f32 = 486.13;
/// The hydrogen C line, 656.27 nm.
pub const C_LINE_NM: f32 = 656.27;

impl Ior {
    /// n at wavelength `lambda_nm` (nanometres).
    ///
    /// * Constant: n.
    /// * Cauchy: n = A + B/λ² + C/λ⁴, λ in µm (A. Cauchy 1836).
    /// * Sellmeier: n² = 1 + Σᵢ Bᵢλ²/(λ² − Cᵢ), λ in µm (W. Sellmeier 1871; the form of
    ///   the Schott catalogue).
    /// * Abbe: the two-term Cauchy curve through n_d at λ_d with Abbe number
    ///   V_d = (n_d − 1)/(n_F − n_C): B = (n_d − 1)/(V_d·(1/λ_F² − 1/λ_C²)),
    ///   A = n_d − B/λ_d² (glTF `KHR_materials_dispersion`, "Implementation").
    ///   V_d = 0 or ∞ means no dispersion. With λ in nm this is glTF's closed form
    ///   n(λ) = max(n_d + (n_d − 1)/V_d·(523655/λ² − 1.5168), 1), clamped to 1 as there.
    #[inline]
    #[must_use]
    pub fn at(&self, lambda_nm: f32) -> f32 {
        let l = f64::from(lambda_nm) * 1e-3;
        let l2 = l * l;
        match *self {
            Ior::Constant(n) => n,
            Ior::Cauchy { a, b, c } => (f64::from(a) + f64::from(b) / l2 + f64::from(c) / (l2 * l2)) as f32,
            Ior::Sellmeier { b, c } => {
                let sum: f64 = (0..3).map(|i| f64::from(b[i]) * l2 / (l2 - f64::from(c[i]))).sum();
                (1.0 + sum).max(0.0).sqrt() as f32
            }
            Ior::Abbe { n_d, v_d } => match abbe_cauchy(n_d, v_d) {
                None => n_d,
                Some(ab) => abbe_at(ab, lambda_nm),
            },
        }
    }

    /// [`Self::at`] at each of `lambdas_nm`, bit for bit, with the model's constants
    /// worked out once: spectral transport evaluates all wavelengths of a hit together.
    #[must_use]
    pub fn at_each<const C: usize>(&self, lambdas_nm: &[f32; C]) -> [f32; C] {
        let mut n = [0.0; C];
        match *self {
            Ior::Abbe { n_d, v_d } => match abbe_cauchy(n_d, v_d) {
                None => n.fill(n_d),
                Some(ab) => {
                    for (n, &lambda) in n.iter_mut().zip(lambdas_nm) {
                        *n = abbe_at(ab, lambda);
                    }
                }
            },
            _ => {
                for (n, &lambda) in n.iter_mut().zip(lambdas_nm) {
                    *n = self.at(lambda);
                }
            }
        }
        n
    }

    /// n for RGB rendering: [`Ior::at`] at [`RGB_WAVELENGTH_NM`] (exact for constants).
    #[must_use]
    pub fn rgb(&self) -> f32 {
        self.at(RGB_WAVELENGTH_NM)
    }
}

/// The Cauchy coefficients (A, B), λ in µm, of the Abbe model (see [`Ior::at`]); `None`
/// for no dispersion (V_d = 0 or not finite).
#[inline]
fn abbe_cauchy(n_d: f32, v_d: f32) -> Option<(f64, f64)> {
    if v_d == 0.0 || !v_d.is_finite() {
        return None;
    }
    let inv2 = |nm: f32| 1.0 / (f64::from(nm) * 1e-3).powi(2);
    let b = (f64::from(n_d) - 1.0) / (f64::from(v_d) * (inv2(F_LINE_NM) - inv2(C_LINE_NM)));
    let a = f64::from(n_d) - b * inv2(D_LINE_NM);
    Some((a, b))
}

/// n at `lambda_nm` of the Abbe model with the Cauchy coefficients `(a, b)` of
/// [`abbe_cauchy`], clamped to 1.
#[inline]
fn abbe_at((a, b): (f64, f64), lambda_nm: f32) -> f32 {
    let l = f64::from(lambda_nm) * 1e-3;
    (a + b / (l * l)).max(1.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Schott N-BK7 (catalogue 2017): n_d = 1.5168, V_d = 64.17 (the catalogue's digits).
    #[allow(clippy::excessive_precision)]
    const BK7: Ior = Ior::Sellmeier {
        b: [1.039_612_12, 0.231_792_344, 1.010_469_45],
        c: [0.006_000_698_67, 0.020_017_914_4, 103.560_653],
    };

    #[test]
    fn bk7_sellmeier_matches_the_catalogue() {
        assert!((BK7.at(D_LINE_NM) - 1.5168).abs() < 5e-5, "n_d = {}", BK7.at(D_LINE_NM));
        let v = (BK7.at(D_LINE_NM) - 1.0) / (BK7.at(F_LINE_NM) - BK7.at(C_LINE_NM));
        assert!((v - 64.17).abs() < 0.05, "V_d = {v}");
        assert!(BK7.at(400.0) > BK7.at(700.0), "normal dispersion");
    }

    #[test]
    fn abbe_curve_passes_through_n_d_with_its_abbe_number() {
        let ior = Ior::Abbe { n_d: 1.5168, v_d: 64.17 };
        assert!((ior.at(D_LINE_NM) - 1.5168).abs() < 1e-6);
        let v = (ior.at(D_LINE_NM) - 1.0) / (ior.at(F_LINE_NM) - ior.at(C_LINE_NM));
        assert!((v - 64.17).abs() < 0.01, "V_d = {v}");
        assert_eq!(Ior::Abbe { n_d: 1.5, v_d: 0.0 }.at(450.0), 1.5);
    }

    #[test]
    fn abbe_is_gltf_closed_form() {
        // KHR_materials_dispersion: n(λ) = max(n_d + (n_d − 1)/V_d·(523655/λ² − 1.5168), 1).
        let gltf = |n_d: f32, v_d: f32, l: f32| (n_d + (n_d - 1.0) / v_d * (523_655.0 / (l * l) - 1.5168)).max(1.0);
        for (n_d, v_d) in [(1.5168, 64.17), (2.417, 55.3), (1.33, 55.7), (1.7, 20.0)] {
            let ior = Ior::Abbe { n_d, v_d };
            for l in [360.0, 400.0, 486.13, 587.56, 656.27, 830.0] {
                assert!((ior.at(l) - gltf(n_d, v_d, l)).abs() < 2e-5, "n_d {n_d}, V_d {v_d}, λ {l}");
            }
        }
        // An extreme dispersion that would go under 1 in the red is clamped to 1.
        assert_eq!(Ior::Abbe { n_d: 1.05, v_d: 0.5 }.at(830.0), 1.0);
    }

    #[test]
    fn presets_match_reference_indices() {
        // Reference n_d (refractiveindex.info): fused silica (Malitson 1965) 1.4585,
        // diamond (Peter 1923) 2.4175 at 589 nm, water 1.3330 at 589 nm (20 °C).
        let silica =
            Ior::Sellmeier { b: [0.696_166_3, 0.407_942_6, 0.897_479_4], c: [0.004_679_148, 0.013_512_063, 97.934] };
        assert!((silica.at(D_LINE_NM) - 1.4585).abs() < 2e-4, "{}", silica.at(D_LINE_NM));
        let diamond = Ior::Sellmeier { b: [0.3306, 4.3356, 0.0], c: [0.030_625, 0.011_236, 0.0] };
        assert!((diamond.at(589.3) - 2.4175).abs() < 1e-3, "{}", diamond.at(589.3));
        let water = Ior::Cauchy { a: 1.3239, b: 0.003_141, c: 0.0 };
        assert!((water.at(589.3) - 1.3330).abs() < 5e-4, "{}", water.at(589.3));
        // Diamond's fire: V_d ≈ 55 (n_F − n_C ≈ 0.026), and "dispersion" n(430.8) − n(686.7) = 0.044.
        let v = (diamond.at(D_LINE_NM) - 1.0) / (diamond.at(F_LINE_NM) - diamond.at(C_LINE_NM));
        assert!((v - 55.3).abs() < 1.5, "V_d = {v}");
        assert!((diamond.at(430.8) - diamond.at(686.7) - 0.044).abs() < 0.002);
    }

    #[test]
    fn cauchy_and_constant() {
        // BK7 fit A = 1.5046, B = 0.00420 µm²: n(0.5 µm) = 1.5046 + 0.0042/0.25.
        let ior = Ior::Cauchy { a: 1.5046, b: 0.00420, c: 0.0 };
        assert!((ior.at(500.0) - (1.5046 + 0.0042 / 0.25)).abs() < 1e-6);
        assert_eq!(Ior::Constant(1.33).rgb(), 1.33);
        assert_eq!(Ior::Constant(f32::INFINITY).rgb(), f32::INFINITY);
        assert!((BK7.rgb() - BK7.at(589.3)).abs() == 0.0);
    }

    #[test]
    fn at_each_is_at_bit_for_bit() {
        let lambdas: [f32; 8] = [360.0, 400.5, 486.13, 555.0, 587.56, 656.27, 700.25, 830.0];
        for ior in [
            BK7,
            Ior::Cauchy { a: 1.5046, b: 0.00420, c: 1e-4 },
            Ior::Constant(1.5),
            Ior::Constant(f32::INFINITY),
            Ior::Abbe { n_d: 1.75, v_d: 20.0 },
            Ior::Abbe { n_d: 1.01, v_d: 0.5 }, // clamped to 1 at the blue end
            Ior::Abbe { n_d: 1.5, v_d: 0.0 },
            Ior::Abbe { n_d: 1.5, v_d: f32::INFINITY },
        ] {
            let all = ior.at_each(&lambdas);
            for (&l, n) in lambdas.iter().zip(all) {
                assert_eq!(n.to_bits(), ior.at(l).to_bits(), "{ior:?} at {l} nm");
            }
        }
    }
}
