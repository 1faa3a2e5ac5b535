//! Colorimetry for spectral rendering: the CIE 1931 2° colour matching functions, the
//! CIE standard illuminant D65, and XYZ → linear sRGB.
//!
//! * Colour matching functions x̄, ȳ, z̄: the CIE 1931 2° table at 1 nm
//!   (`cie_1931.rs`), linearly interpolated between its samples.
//! * D65: the CIE relative spectral power distribution (ISO 11664-2), 360–830 nm at
//!   10 nm, linearly interpolated.
//! * Blackbody emitters: Planck's law B(λ, T) ∝ λ⁻⁵/(exp(c₂/(λT)) − 1), with
//!   c₂ = hc/k = 1.438776877·10⁻² m·K (CODATA 2018), normalised to luminance Y = 1
//!   like k·D65 ([`Blackbody`]).
//! * XYZ → linear sRGB (IEC 61966-2-1, D65 white): the standard matrix
//!   R = 3.2404542X − 1.5371385Y − 0.4985314Z, G = −0.9692660X + 1.8760108Y + 0.0415560Z,
//!   B = 0.0556434X − 0.2040259Y + 1.0572252Z. Out-of-gamut colours come out with
//!   negative components, which the film and its EXR output keep; the PNG output
//!   clamps them to 0 ([`clamp_gamut`] is that clamp).

use std::sync::LazyLock;

use glam::{Mat3, Vec3};

use super::cie_1931::CMF_1931;

/// Shortest wavelength sampled (nm).
pub const LAMBDA_MIN: f32 = 360.0;
/// Longest wavelength sampled (nm).
pub const LAMBDA_MAX: f32 = 830.0;

/// The CIE 1931 2° colour matching functions (x̄, ȳ, z̄) at `lambda` nm: the 1 nm
/// table, linear between samples, 0 outside 360–830 nm (NaN gives 0).
#[inline]
#[must_use]
pub fn cmf(lambda: f32) -> Vec3 {
    let Some((i, t)) = on_1nm_grid(lambda) else { return Vec3::ZERO };
    let (a, b) = (Vec3::from_array(CMF_1931[i]), Vec3::from_array(CMF_1931[i + 1]));
    a + (b - a) * t
}

/// Where `lambda` nm falls on the 1 nm grid from 360 to 830 nm of the CMF and blackbody
/// tables (and of the spectral lookup table of [`super::spectrum`]):
/// the sample below it, `i` (at most the last but one), and the fraction `t` of the
/// way to the next; `None` outside the grid and for NaN.
#[inline]
pub(super) fn on_1nm_grid(lambda: f32) -> Option<(usize, f32)> {
    let x = lambda - LAMBDA_MIN;
    if !(0.0..=LAMBDA_MAX - LAMBDA_MIN).contains(&x) {
        return None;
    }
    Some(within_1nm_grid(lambda))
}

/// [`on_1nm_grid`] of a wavelength known to lie in 360–830 nm, without the test: for
/// the wavelengths of a sample, whose place on the grid is found once for every
/// table that is looked up there.
#[inline]
pub(super) fn within_1nm_grid(lambda: f32) -> (usize, f32) {
    let x = lambda - LAMBDA_MIN;
    let i = (x as i32).clamp(0, CMF_1931.len() as i32 - 2) as usize;
    (i, x - i as f32)
}

/// CIE D65 relative spectral power, 360 to 830 nm every 10 nm (CIE 15:2004, table T.1).
const D65: [f32; 48] = [
    46.6383, 52.0891, 49.9755, 54.6482, 82.7549, 91.486, 93.4318, 86.6823, 104.865, 117.008, 117.812, 114.861, 115.923,
    108.811, 109.354, 107.802, 104.790, 107.689, 104.405, 104.046, 100.000, 96.3342, 95.788, 88.6856, 90.0062, 89.5991,
    87.6987, 83.2886, 83.6992, 80.0268, 80.2146, 82.2778, 78.2842, 69.7213, 71.6091, 74.349, 61.604, 69.8856, 75.087,
    63.5927, 46.4182, 66.8054, 63.3828, 64.304, 59.4519, 51.959, 57.4406, 60.3125,
];

/// D65's relative power at `lambda` nm (linear between the 10 nm samples; the end
/// values outside 360–830 nm).
#[must_use]
pub fn d65(lambda: f32) -> f32 {
    let x = ((lambda - LAMBDA_MIN) / 10.0).clamp(0.0, (D65.len() - 1) as f32);
    let i = (x as usize).min(D65.len() - 2);
    let t = x - i as f32;
    D65[i] * (1.0 - t) + D65[i + 1] * t
}

/// ∫ f(λ) dλ over [360, 830] nm by the midpoint rule at 0.5 nm.
pub fn integrate(f: impl Fn(f32) -> Vec3) -> Vec3 {
    let steps = 940;
    let h = (LAMBDA_MAX - LAMBDA_MIN) / steps as f32;
    (0..steps).map(|i| f(LAMBDA_MIN + (i as f32 + 0.5) * h) * h).sum()
}

/// XYZ → linear sRGB (Rec. 709 primaries, D65 white).
pub const XYZ_TO_SRGB: Mat3 = Mat3::from_cols(
    Vec3::new(3.240_454_2, -0.969_266, 0.055_643_4),
    Vec3::new(-1.537_138_5, 1.876_010_8, -0.204_025_9),
    Vec3::new(-0.498_531_4, 0.041_556, 1.057_225_2),
);

/// The normalisation of the illuminant: k = 1/∫ȳ(λ)·D65(λ) dλ, so that the
/// illuminant spectrum k·D65 has luminance Y = 1.
pub static D65_SCALE: LazyLock<f32> = LazyLock::new(|| 1.0 / integrate(|l| cmf(l) * d65(l)).y);

/// Per-channel white balance: 1/(linear sRGB of k·D65). The sRGB matrix is rounded
/// to seven digits and D65 is tabulated, so this is (1, 1, 1) to within 10⁻³; it
/// removes that residue, so that the white light of an RGB scene stays exactly white
/// in spectral mode.
pub static WHITE_BALANCE: LazyLock<Vec3> =
    LazyLock::new(|| Vec3::ONE / (XYZ_TO_SRGB * integrate(|l| cmf(l) * d65(l) * *D65_SCALE)));

/// XYZ → white-balanced linear sRGB (unclamped: out-of-gamut colours are negative).
#[inline]
#[must_use]
pub fn xyz_to_linear_srgb(xyz: Vec3) -> Vec3 {
    (XYZ_TO_SRGB * xyz) * *WHITE_BALANCE
}

/// Planck's second radiation constant c₂ = hc/k (m·K).
const C2: f64 = 1.438_776_877e-2;

/// Planck's law without its constant factor: λ⁻⁵/(exp(c₂/(λT)) − 1), λ in metres,
/// in f64 (at 500 K and 360 nm the exponent is 80, beyond f32's range of e⁸⁸ only a
/// little, and the normalisation divides by such values).
fn planck(lambda_nm: f64, kelvin: f64) -> f64 {
    let l = lambda_nm * 1e-9;
    1.0 / (l.powi(5) * (C2 / (l * kelvin)).exp_m1())
}

/// A blackbody emitter at a temperature: its spectrum normalised to luminance Y = 1
/// (the white light's k·D65 has Y = 1 too, so a light's intensity keeps its meaning),
/// and that spectrum's white-balanced linear sRGB for RGB transport.
#[derive(Clone, Debug, PartialEq)]
pub struct Blackbody {
    /// The normalised spectrum every 1 nm from 360 nm, for [`Self::at`]: exp() per
    /// wavelength per light sample was a tenth of spectral transport's instructions.
    table: Box<[f32]>,
    /// The linear sRGB of the normalised spectrum (components clamped to ≥ 0: below
    /// about 1900 K the Planckian locus leaves the sRGB gamut).
    pub rgb: Vec3,
}

impl Blackbody {
    /// The emitter at `kelvin` (> 0).
    #[must_use]
    pub fn new(kelvin: f32) -> Self {
        let kelvin = f64::from(kelvin);
        // Scale to the peak first (Wien: λ_max = 2.897771955·10⁶ nm·K / T), so the
        // integral is of numbers near 1.
        let peak = (2.897_771_955e6 / kelvin).clamp(f64::from(LAMBDA_MIN), f64::from(LAMBDA_MAX));
        let to_peak = 1.0 / planck(peak, kelvin);
        let table = (0..CMF_1931.len()).map(|i| (planck(f64::from(LAMBDA_MIN) + i as f64, kelvin) * to_peak) as f32);
        let mut b = Blackbody { table: table.collect(), rgb: Vec3::ZERO };
        // Normalise what `at` gives (the interpolated spectrum) to Y = 1.
        let y = integrate(|l| cmf(l) * b.at(l)).y;
        b.table.iter_mut().for_each(|v| *v /= y);
        b.rgb = clamp_gamut(xyz_to_linear_srgb(integrate(|l| cmf(l) * b.at(l))));
        b
    }

    /// The normalised spectral radiance at `lambda` nm: linear between the 1 nm samples
    /// of Planck's law (relative error below 10⁻³ from 1000 K, 2·10⁻⁴ from 2000 K;
    /// 0 outside 360–830 nm).
    #[inline]
    #[must_use]
    pub fn at(&self, lambda: f32) -> f32 {
        let Some((i, t)) = on_1nm_grid(lambda) else { return 0.0 };
        self.on_grid(i, t)
    }

    /// [`Self::at`] at the place `(i, t)` on the 1 nm grid that [`within_1nm_grid`]
    /// gives.
    #[inline]
    #[must_use]
    pub(super) fn on_grid(&self, i: usize, t: f32) -> f32 {
        let (a, b) = (self.table[i], self.table[i + 1]);
        a + (b - a) * t
    }
}

/// Out-of-gamut handling for display: negative components (colours outside the sRGB
/// gamut, such as a single wavelength) are clamped to 0, NaN becomes 0. The film keeps
/// them; the 8-bit PNG output clamps each channel the same way.
#[inline]
#[must_use]
pub fn clamp_gamut(rgb: Vec3) -> Vec3 {
    let c = |v: f32| if v > 0.0 { v } else { 0.0 };
    Vec3::new(c(rgb.x), c(rgb.y), c(rgb.z))
}

/// Chromaticity (x, y) = (X, Y)/(X + Y + Z).
#[must_use]
pub fn chromaticity(xyz: Vec3) -> (f32, f32) {
    let s = xyz.x + xyz.y + xyz.z;
    (xyz.x / s, xyz.y / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cmf_is_the_1931_table() {
        // Table values at its peaks and ends, reproduced at whole nanometres.
        let near = |a: f32, b: f32| (a - b).abs() < 1e-6;
        assert!(near(cmf(599.0).x, 1.06291), "{}", cmf(599.0).x);
        assert_eq!(cmf(555.0).y, 1.0);
        assert!(near(cmf(446.0).z, 1.782968), "{}", cmf(446.0).z);
        assert_eq!(cmf(360.0), Vec3::new(0.0001299, 3.917e-6, 0.0006061));
        assert_eq!(cmf(830.0), Vec3::new(1.251141e-6, 4.5181e-7, 0.0));
        // Linear between samples; zero outside the table.
        assert!((cmf(554.5).y - (0.9997482 + 1.0) / 2.0).abs() < 1e-6, "{}", cmf(554.5).y);
        assert_eq!(cmf(359.9), Vec3::ZERO);
        assert_eq!(cmf(830.1), Vec3::ZERO);
        assert_eq!(cmf(f32::NAN), Vec3::ZERO);
        // Equal-energy white sums to (nearly) equal X, Y, Z; Σȳ·1 nm = 106.857 (the
        // luminous normalisation pbrt-v4 calls CIE_Y_integral).
        let sum: Vec3 = CMF_1931.iter().map(|&c| Vec3::from_array(c)).sum();
        assert!((sum.y - 106.856_895).abs() < 1e-3, "{sum}");
        assert!((sum.x - 106.8654).abs() < 1e-3 && (sum.z - 106.8922).abs() < 1e-3, "{sum}");
        let (x, y) = chromaticity(sum);
        assert!((x - 1.0 / 3.0).abs() < 1e-4 && (y - 1.0 / 3.0).abs() < 1e-4, "({x}, {y})");
    }

    #[test]
    fn d65_has_the_srgb_white_point() {
        assert_eq!(d65(560.0), 100.0);
        assert!((d65(565.0) - 98.1671).abs() < 1e-3);
        let (x, y) = chromaticity(integrate(|l| cmf(l) * d65(l)));
        // The sRGB white (0.3127, 0.3290), to the precision of the table (D65's own
        // 4-digit chromaticity is (0.31272, 0.32903)).
        assert!((x - 0.31272).abs() < 2e-4 && (y - 0.32903).abs() < 2e-4, "({x}, {y})");
        let wb = *WHITE_BALANCE;
        assert!((wb - Vec3::ONE).abs().max_element() < 2e-3, "white balance {wb}");
        let white = xyz_to_linear_srgb(integrate(|l| cmf(l) * d65(l) * *D65_SCALE));
        assert!((white - Vec3::ONE).abs().max_element() < 1e-5);
    }

    #[test]
    fn blackbody_follows_planck_and_has_unit_luminance() {
        for kelvin in [500.0, 1000.0, 2856.0, 6504.0, 40_000.0, 100_000.0] {
            let b = Blackbody::new(kelvin);
            let xyz = integrate(|l| cmf(l) * b.at(l));
            assert!((xyz.y - 1.0).abs() < 1e-4, "{kelvin} K: Y = {}", xyz.y);
            // The 1 nm table against Planck's law between its samples.
            if kelvin >= 1000.0 {
                let k = f64::from(kelvin);
                let ratio = f64::from(b.at(600.0)) / planck(600.0, k);
                for l in (0..940).map(|i| 360.25 + 0.5 * i as f32) {
                    let exact = planck(f64::from(l), k) * ratio;
                    let rel = (f64::from(b.at(l)) - exact).abs() / exact;
                    assert!(rel < if kelvin >= 2000.0 { 2e-4 } else { 1e-3 }, "{kelvin} K at {l} nm: {rel}");
                }
            }
            assert!(b.rgb.is_finite() && b.rgb.min_element() >= 0.0, "{kelvin} K: {}", b.rgb);
            assert!((360..=830).all(|l| b.at(l as f32).is_finite() && b.at(l as f32) >= 0.0));
        }
        // Wien's displacement law: the peak at 2.8978·10⁶/T nm.
        let b = Blackbody::new(5000.0);
        let peak = (360..=830).max_by(|&a, &c| b.at(a as f32).total_cmp(&b.at(c as f32))).unwrap();
        assert!((peak as f32 - 579.55).abs() <= 1.0, "peak at {peak} nm");
        // CIE illuminant A is a blackbody at 2856 K with c₂ = 1.4388·10⁻² m·K (CIE
        // 015:2004), i.e. 2856·1.438776877/1.4388 K with ours; its chromaticity is
        // (0.44757, 0.40745).
        let a = Blackbody::new(2856.0 * 1.438_776_9 / 1.4388);
        let (x, y) = chromaticity(integrate(|l| cmf(l) * a.at(l)));
        assert!((x - 0.44757).abs() < 2e-4 && (y - 0.40745).abs() < 2e-4, "A at ({x}, {y})");
        // Warm is red, hot is blue; 6504 K is near the D65 white.
        let (warm, hot, d65ish) =
            (Blackbody::new(3200.0).rgb, Blackbody::new(12_000.0).rgb, Blackbody::new(6504.0).rgb);
        assert!(warm.x > warm.y && warm.y > warm.z, "{warm}");
        assert!(hot.z > hot.y && hot.y > hot.x, "{hot}");
        assert!((d65ish - Vec3::ONE).abs().max_element() < 0.1, "{d65ish}");
    }

    #[test]
    fn srgb_matrix_maps_the_primaries() {
        // The sRGB red primary (0.64, 0.33) with Y = 0.2126 is linear (1, 0, 0).
        let (x, y, big_y) = (0.64f32, 0.33f32, 0.212_639);
        let xyz = Vec3::new(x / y * big_y, big_y, (1.0 - x - y) / y * big_y);
        let rgb = XYZ_TO_SRGB * xyz;
        assert!((rgb - Vec3::X).abs().max_element() < 1e-3, "{rgb}");
        assert_eq!(clamp_gamut(Vec3::new(-0.1, f32::NAN, 0.5)), Vec3::new(0.0, 0.0, 0.5));
    }
}
