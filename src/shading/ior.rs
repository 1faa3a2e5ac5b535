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
    ///   V_d = 0 or ∞ means no dispersion.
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
            Ior::Abbe { n_d, v_d } => {
                if v_d == 0.0 || !v_d.is_finite() {
                    return n_d;
                }
                let inv2 = |nm: f32| 1.0 / (f64::from(nm) * 1e-3).powi(2);
                let b = (f64::from(n_d) - 1.0) / (f64::from(v_d) * (inv2(F_LINE_NM) - inv2(C_LINE_NM)));
                let a = f64::from(n_d) - b * inv2(D_LINE_NM);
                (a + b / l2) as f32
            }
        }
    }

    /// n for RGB rendering: [`Ior::at`] at [`RGB_WAVELENGTH_NM`] (exact for constants).
    #[must_use]
    pub fn rgb(&self) -> f32 {
        self.at(RGB_WAVELENGTH_NM)
    }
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
    fn cauchy_and_constant() {
        // BK7 fit A = 1.5046, B = 0.00420 µm²: n(0.5 µm) = 1.5046 + 0.0042/0.25.
        let ior = Ior::Cauchy { a: 1.5046, b: 0.00420, c: 0.0 };
        assert!((ior.at(500.0) - (1.5046 + 0.0042 / 0.25)).abs() < 1e-6);
        assert_eq!(Ior::Constant(1.33).rgb(), 1.33);
        assert_eq!(Ior::Constant(f32::INFINITY).rgb(), f32::INFINITY);
        assert!((BK7.rgb() - BK7.at(589.3)).abs() == 0.0);
    }
}
