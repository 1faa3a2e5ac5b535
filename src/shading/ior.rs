//! Index of refraction n(λ) of the [`Ior`] models.
//!
//! RGB rendering evaluates every dispersive IOR at [`RGB_WAVELENGTH_NM`] (the sodium D
//! line, where glass catalogues quote "n_D"); spectral rendering evaluates it per
//! wavelength.

use std::fmt;

use serde::Deserialize;
use serde::de::{self, MapAccess, Visitor, value::MapAccessDeserializer};

use super::cie::{LAMBDA_MAX, LAMBDA_MIN};

/// The wavelength RGB rendering evaluates IORs at: the sodium D line, 589.3 nm.
pub const RGB_WAVELENGTH_NM: f32 = 589.3;

/// The helium d line, 587.56 nm, where n_d and the Abbe number are defined.
pub const D_LINE_NM: f32 = 587.56;
/// The hydrogen F line, 486.13 nm.
pub const F_LINE_NM: f32 = 486.13;
/// The hydrogen C line, 656.27 nm.
pub const C_LINE_NM: f32 = 656.27;

/// Index of refraction n(λ), λ in nanometres.
///
/// Scene files write the dispersion formulas as tables (`{ cauchy = { a, b, c } }`,
/// λ in µm), read by this type's own `Deserialize`; a constant is a plain number
/// ([`IorDef::Number`]).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Ior {
    /// The same n at every wavelength. glTF's `ior = 0` (infinite) is `f32::INFINITY`.
    #[serde(skip_deserializing)]
    Constant(f32),
    /// Cauchy: n = A + B/λ² + C/λ⁴, λ in micrometres.
    Cauchy {
        /// A.
        a: f32,
        /// B (µm²).
        b: f32,
        /// C (µm⁴), default 0 in scene files.
        #[serde(default)]
        c: f32,
    },
    /// Sellmeier: n² = 1 + Σ Bᵢλ²/(λ² − Cᵢ), λ in micrometres.
    Sellmeier {
        /// B₁..B₃.
        b: [f32; 3],
        /// C₁..C₃ (µm²).
        c: [f32; 3],
    },
    /// glTF `KHR_materials_dispersion`: n_d at 587.6 nm and Abbe number V_d.
    Abbe {
        /// n at the helium d line.
        n_d: f32,
        /// Abbe number (20/`dispersion`).
        v_d: f32,
    },
}

impl Ior {
    /// True when n varies with wavelength (the scene then needs spectral rendering).
    #[must_use]
    pub fn is_dispersive(&self) -> bool {
        !matches!(self, Ior::Constant(_))
    }
}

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
            Ior::Sellmeier { b, c } => sellmeier_n2(b, c, l2).max(0.0).sqrt() as f32,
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

    /// Checks that the renderer can use this IOR at every wavelength spectral transport
    /// samples, 360–830 nm ([`LAMBDA_MIN`]–[`LAMBDA_MAX`]): the loaders call it so that
    /// a curve fitted for another range, or a typo in a coefficient, is an error at load
    /// naming the material rather than a black or NaN image.
    ///
    /// * Constant: n positive (not NaN). Infinity is allowed (glTF's `ior = 0`), and so is
    ///   0 < n < 1, a relative index (a bubble of air modelled inside glass).
    /// * Cauchy: coefficients finite, n ≥ 1 and finite over the range. n is a quadratic in
    ///   1/λ², so its extremes are at the ends or at the vertex: the check is exact.
    /// * Sellmeier: coefficients finite, no pole (λ² = Cᵢ with Bᵢ ≠ 0) inside the range,
    ///   and n ≥ 1 at every nanometre of it (finite coefficients keep n finite there).
    ///   Between poles each term is monotonic in λ, so for coefficients of one sign
    ///   (every catalogue glass) the extremes are at the ends, on that grid.
    /// * Abbe: n_d finite, V_d positive (0 or ∞: no dispersion, checked as a constant),
    ///   and with dispersion n_d ≥ 1 and n finite. Where an extreme dispersion takes the
    ///   curve under 1 it is clamped to 1, as `KHR_materials_dispersion` defines.
    ///
    /// # Errors
    /// One line saying what is wrong and at which wavelength, e.g.
    /// `Sellmeier IOR has a pole at 412 nm (C₂ = 0.1697 µm²), inside 360–830 nm`; the
    /// caller puts the file and the material in front.
    pub fn check(&self) -> Result<(), String> {
        match *self {
            Ior::Constant(n) => check_constant("IOR", n),
            Ior::Cauchy { a, b, c } => check_cauchy(a, b, c),
            Ior::Sellmeier { b, c } => check_sellmeier(b, c),
            Ior::Abbe { n_d, v_d } => {
                if !n_d.is_finite() {
                    return Err(format!("Abbe IOR: n_d = {n_d} is not finite"));
                }
                if v_d.is_nan() || v_d < 0.0 {
                    return Err(format!("Abbe IOR: V_d = {v_d} must be positive (or 0 for no dispersion)"));
                }
                if abbe_cauchy(n_d, v_d).is_none() {
                    return check_constant("IOR n_d", n_d);
                }
                if n_d < 1.0 {
                    return Err(format!("Abbe IOR has n_d = {n_d} < 1 ({AT_LEAST_1})"));
                }
                // B > 0: n is largest at the blue end.
                match self.at(LAMBDA_MIN) {
                    n if n.is_finite() => Ok(()),
                    _ => Err(format!("Abbe IOR is not finite at {LAMBDA_MIN:.0} nm (V_d is too small)")),
                }
            }
        }
    }
}

/// The rule the IOR checks hold curves to, for their messages.
const AT_LEAST_1: &str = "n must be at least 1 over 360–830 nm";

/// n² = 1 + Σᵢ Bᵢλ²/(λ² − Cᵢ) at λ² = `l2` (µm²); terms with Bᵢ = 0 are absent (not
/// 0/0 at their Cᵢ).
#[inline]
fn sellmeier_n2(b: [f32; 3], c: [f32; 3], l2: f64) -> f64 {
    let term = |i: usize| if b[i] == 0.0 { 0.0 } else { f64::from(b[i]) * l2 / (l2 - f64::from(c[i])) };
    1.0 + term(0) + term(1) + term(2)
}

fn check_constant(what: &str, n: f32) -> Result<(), String> {
    if n > 0.0 { Ok(()) } else { Err(format!("{what} {n} is not positive")) }
}

fn check_cauchy(a: f32, b: f32, c: f32) -> Result<(), String> {
    if !(a.is_finite() && b.is_finite() && c.is_finite()) {
        return Err(format!("Cauchy IOR coefficients must be finite (A = {a}, B = {b}, C = {c})"));
    }
    // n = A + Bx + Cx² with x = 1/λ² (µm⁻²): its extremes over [x(830), x(360)] are at
    // the ends or at the vertex x = −B/2C.
    let x_of = |nm: f64| 1.0 / (nm * 1e-3).powi(2);
    let (x_red, x_blue) = (x_of(f64::from(LAMBDA_MAX)), x_of(f64::from(LAMBDA_MIN)));
    let mut xs = vec![x_blue, x_red];
    let vertex = -f64::from(b) / (2.0 * f64::from(c));
    if c != 0.0 && vertex > x_red && vertex < x_blue {
        xs.push(vertex);
    }
    let n_of = |x: f64| f64::from(a) + f64::from(b) * x + f64::from(c) * x * x;
    let nm_of = |x: f64| 1e3 / x.sqrt();
    if let Some(&x) = xs.iter().find(|&&x| !(n_of(x) as f32).is_finite()) {
        return Err(format!("Cauchy IOR is not finite at {:.0} nm", nm_of(x)));
    }
    let x = xs.into_iter().min_by(|p, q| n_of(*p).total_cmp(&n_of(*q))).unwrap_or(x_red);
    let n = n_of(x);
    if n < 1.0 {
        return Err(format!("Cauchy IOR gives n = {n:.4} < 1 at {:.0} nm ({AT_LEAST_1})", nm_of(x)));
    }
    Ok(())
}

fn check_sellmeier(b: [f32; 3], c: [f32; 3]) -> Result<(), String> {
    if !b.iter().chain(&c).all(|v| v.is_finite()) {
        return Err(format!("Sellmeier IOR coefficients must be finite (B = {b:?}, C = {c:?})"));
    }
    const SUBSCRIPT: [&str; 3] = ["₁", "₂", "₃"];
    for i in 0..3 {
        let pole_nm = 1e3 * f64::from(c[i]).sqrt();
        if b[i] != 0.0 && (f64::from(LAMBDA_MIN)..=f64::from(LAMBDA_MAX)).contains(&pole_nm) {
            return Err(format!(
                "Sellmeier IOR has a pole at {pole_nm:.0} nm (C{} = {} µm²), inside 360–830 nm",
                SUBSCRIPT[i], c[i]
            ));
        }
    }
    // Every nanometre, blue to red; the lowest n² and where. n stays finite: with f32
    // coefficients and no pole inside the range, |λ² − Cᵢ| ≥ 1e-8 µm² or so, and
    // Bᵢλ²/(λ² − Cᵢ) < 3.4e38 · 0.7 / 1e-8, whose root is far below f32::MAX.
    let mut lowest = (f64::INFINITY, LAMBDA_MIN);
    for nm in (LAMBDA_MIN as u32)..=(LAMBDA_MAX as u32) {
        let l = f64::from(nm) * 1e-3;
        let n2 = sellmeier_n2(b, c, l * l);
        if n2 < lowest.0 {
            lowest = (n2, nm as f32);
        }
    }
    match lowest {
        (n2, nm) if n2 < 0.0 => Err(format!("Sellmeier IOR gives n² = {n2:.4} < 0 at {nm:.0} nm ({AT_LEAST_1})")),
        (n2, nm) if n2 < 1.0 => {
            Err(format!("Sellmeier IOR gives n = {:.4} < 1 at {nm:.0} nm ({AT_LEAST_1})", n2.sqrt()))
        }
        _ => Ok(()),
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

/// Named dispersion presets (Sellmeier, except water: a Cauchy fit to n_F and n_C at
/// 20 °C).
pub const PRESETS: &[(&str, Ior)] = &[
    (
        "bk7",
        Ior::Sellmeier { b: [1.039_612, 0.231_792_34, 1.010_469_5], c: [0.006_000_699, 0.020_017_914, 103.560_65] },
    ),
    (
        "fused_silica",
        Ior::Sellmeier { b: [0.696_166_3, 0.407_942_6, 0.897_479_4], c: [0.004_679_148, 0.013_512_063, 97.934] },
    ),
    ("water", Ior::Cauchy { a: 1.3239, b: 0.003_141, c: 0.0 }),
    ("diamond", Ior::Sellmeier { b: [0.3306, 4.3356, 0.0], c: [0.030_625, 0.011_236, 0.0] }),
];

/// An IOR as scene files write it: `ior = 1.5`, `"bk7"`, `{ cauchy = {...} }`,
/// `{ sellmeier = {...} }` or `{ abbe = {...} }`.
#[derive(Debug)]
pub enum IorDef {
    /// A constant n.
    Number(f32),
    /// A name of [`PRESETS`].
    Preset(String),
    /// A dispersion formula (never [`Ior::Constant`]).
    Table(Ior),
}

impl<'de> Deserialize<'de> for IorDef {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = IorDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number, a preset name, or { cauchy | sellmeier | abbe = { ... } }")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<IorDef, E> {
                Ok(IorDef::Number(v as f32))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<IorDef, E> {
                Ok(IorDef::Number(v as f32))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<IorDef, E> {
                Ok(IorDef::Number(v as f32))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<IorDef, E> {
                Ok(IorDef::Preset(v.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<IorDef, A::Error> {
                Ior::deserialize(MapAccessDeserializer::new(map)).map(IorDef::Table)
            }
        }
        d.deserialize_any(V)
    }
}

impl Ior {
    /// The IOR `def` describes: a number, a preset ([`PRESETS`]) or a formula, positive
    /// and finite, and a glass over 360–830 nm ([`Ior::check`]).
    ///
    /// # Errors
    /// What is wrong with it, one line.
    pub fn from_def(def: &IorDef) -> Result<Ior, String> {
        let ior = match def {
            IorDef::Number(n) => Ior::Constant(*n),
            IorDef::Preset(name) => match PRESETS.iter().find(|(n, _)| n == name) {
                Some((_, ior)) => *ior,
                None => {
                    let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
                    return Err(format!("unknown preset `{name}`, expected one of {}", names.join(", ")));
                }
            },
            IorDef::Table(ior) => *ior,
        };
        let ok = match ior {
            Ior::Constant(n) => n.is_finite() && n > 0.0,
            Ior::Cauchy { a, b, c } => a > 0.0 && a.is_finite() && b.is_finite() && c.is_finite(),
            Ior::Sellmeier { b, c } => b.iter().chain(&c).all(|x| x.is_finite() && *x >= 0.0),
            Ior::Abbe { n_d, v_d } => n_d.is_finite() && n_d > 0.0 && v_d.is_finite() && v_d > 0.0,
        };
        if !ok {
            return Err("must be positive and finite".into());
        }
        ior.check()?;
        Ok(ior)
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

    fn check(ior: Ior) -> String {
        ior.check().err().unwrap_or_else(|| "ok".into())
    }

    #[test]
    fn check_accepts_real_glasses_and_constants() {
        let silica =
            Ior::Sellmeier { b: [0.696_166_3, 0.407_942_6, 0.897_479_4], c: [0.004_679_148, 0.013_512_063, 97.934] };
        let diamond = Ior::Sellmeier { b: [0.3306, 4.3356, 0.0], c: [0.030_625, 0.011_236, 0.0] };
        for ior in [
            BK7,
            silica,
            diamond,
            Ior::Cauchy { a: 1.3239, b: 0.003_141, c: 0.0 },
            Ior::Abbe { n_d: 1.5168, v_d: 64.17 },
            Ior::Abbe { n_d: 1.05, v_d: 0.5 }, // under 1 in the red: clamped, as glTF says
            Ior::Abbe { n_d: 1.5, v_d: 0.0 },
            Ior::Abbe { n_d: 0.75, v_d: f32::INFINITY }, // no dispersion: a constant
            Ior::Constant(1.5),
            Ior::Constant(0.75),
            Ior::Constant(f32::INFINITY),
        ] {
            assert_eq!(check(ior), "ok", "{ior:?}");
        }
    }

    #[test]
    fn check_finds_n_under_1_exactly() {
        // n(830 nm) = 0.9 + 0.01/0.83² = 0.914516.
        assert_eq!(
            check(Ior::Cauchy { a: 0.9, b: 0.01, c: 0.0 }),
            "Cauchy IOR gives n = 0.9145 < 1 at 830 nm (n must be at least 1 over 360–830 nm)"
        );
        // n = 1.2 − 0.1x + 0.01x² (x = 1/λ²) is 1.076 and 1.024 at the ends, but 0.95 at its
        // vertex x = 5 µm⁻², λ = 1/√5 µm = 447.2 nm.
        assert_eq!(
            check(Ior::Cauchy { a: 1.2, b: -0.1, c: 0.01 }),
            "Cauchy IOR gives n = 0.9500 < 1 at 447 nm (n must be at least 1 over 360–830 nm)"
        );
        // n² = 1 − 0.2λ²/(λ² − 0.01): 0.78328 at 360 nm (n = 0.88503), 0.79705 at 830 nm.
        assert_eq!(
            check(Ior::Sellmeier { b: [-0.2, 0.0, 0.0], c: [0.01, 0.0, 0.0] }),
            "Sellmeier IOR gives n = 0.8850 < 1 at 360 nm (n must be at least 1 over 360–830 nm)"
        );
        assert_eq!(
            check(Ior::Sellmeier { b: [-2.0, 0.0, 0.0], c: [0.0; 3] }),
            "Sellmeier IOR gives n² = -1.0000 < 0 at 360 nm (n must be at least 1 over 360–830 nm)"
        );
        assert_eq!(
            check(Ior::Abbe { n_d: 0.9, v_d: 20.0 }),
            "Abbe IOR has n_d = 0.9 < 1 (n must be at least 1 over 360–830 nm)"
        );
    }

    #[test]
    fn check_finds_poles_and_non_finite_values() {
        // √0.1697 µm = 411.9 nm.
        assert_eq!(
            check(Ior::Sellmeier { b: [1.0, 0.2, 1.0], c: [0.006, 0.1697, 100.0] }),
            "Sellmeier IOR has a pole at 412 nm (C₂ = 0.1697 µm²), inside 360–830 nm"
        );
        // The ends count: √0.1296 = 0.36, √0.6889 = 0.83.
        assert_eq!(
            check(Ior::Sellmeier { b: [0.0, 0.0, 1.0], c: [0.0, 0.0, 0.1296] }),
            "Sellmeier IOR has a pole at 360 nm (C₃ = 0.1296 µm²), inside 360–830 nm"
        );
        assert_eq!(
            check(Ior::Sellmeier { b: [1.0, 0.0, 0.0], c: [0.6889, 0.0, 0.0] }),
            "Sellmeier IOR has a pole at 830 nm (C₁ = 0.6889 µm²), inside 360–830 nm"
        );
        // Just outside (359.9 nm) is no pole; a term with B = 0 has none, nor a 0/0.
        assert_eq!(check(Ior::Sellmeier { b: [0.01, 0.0, 0.0], c: [0.1295, 0.0, 0.0] }), "ok");
        let absent = Ior::Sellmeier { b: [1.0, 0.0, 0.0], c: [0.01, 0.25, 0.0] };
        assert_eq!(check(absent), "ok");
        assert!(absent.at(500.0).is_finite());
        assert_eq!(check(Ior::Cauchy { a: 3e38, b: 3e38, c: 0.0 }), "Cauchy IOR is not finite at 360 nm");
        assert_eq!(
            check(Ior::Cauchy { a: f32::NAN, b: 0.0, c: 0.0 }),
            "Cauchy IOR coefficients must be finite (A = NaN, B = 0, C = 0)"
        );
        assert_eq!(
            check(Ior::Sellmeier { b: [f32::INFINITY, 0.0, 0.0], c: [0.0; 3] }),
            "Sellmeier IOR coefficients must be finite (B = [inf, 0.0, 0.0], C = [0.0, 0.0, 0.0])"
        );
        assert_eq!(check(Ior::Abbe { n_d: 1.5, v_d: 1e-40 }), "Abbe IOR is not finite at 360 nm (V_d is too small)");
        assert_eq!(
            check(Ior::Abbe { n_d: 1.5, v_d: -3.0 }),
            "Abbe IOR: V_d = -3 must be positive (or 0 for no dispersion)"
        );
        assert_eq!(check(Ior::Abbe { n_d: f32::INFINITY, v_d: 20.0 }), "Abbe IOR: n_d = inf is not finite");
        assert_eq!(check(Ior::Constant(0.0)), "IOR 0 is not positive");
        assert_eq!(check(Ior::Constant(f32::NAN)), "IOR NaN is not positive");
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
