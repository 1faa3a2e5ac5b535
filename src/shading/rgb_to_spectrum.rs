//! RGB → smooth spectrum by B. Smits, "An RGB-to-Spectrum Conversion for Reflectances",
//! Journal of Graphics Tools 4(4), 1999.
//!
//! A colour (r, g, b) is split into white plus at most one secondary (cyan, magenta,
//! yellow) and one primary (red, green, blue): with r the smallest channel and g ≤ b,
//!
//! s(λ) = r·white(λ) + (g − r)·cyan(λ) + (b − g)·blue(λ),
//!
//! and likewise for the other orderings. The seven basis spectra are Smits' table,
//! ten values from 380 to 720 nm; we interpolate them linearly between the sample
//! wavelengths 380 + 340·k/9 nm and hold the end values outside (to 360 and 830 nm).
//! The conversion is linear in the colour for a fixed channel order and exact for
//! greys (white(λ) ≈ 1), which is what keeps a neutral scene neutral.
//!
//! Reflectances (albedos, tints, mirror and attenuation colours) use s(λ) directly;
//! light colours and emission multiply it by the illuminant D65 ([`super::cie`]).

/// Smits' basis spectra, in the order white, cyan, magenta, yellow, red, green, blue.
const BASIS: [[f32; 10]; 7] = [
    [1.0000, 1.0000, 0.9999, 0.9993, 0.9992, 0.9998, 1.0000, 1.0000, 1.0000, 1.0000],
    [0.9710, 0.9426, 1.0007, 1.0007, 1.0007, 1.0007, 0.1564, 0.0000, 0.0000, 0.0000],
    [1.0000, 1.0000, 0.9685, 0.2229, 0.0000, 0.0458, 0.8369, 1.0000, 1.0000, 0.9959],
    [0.0001, 0.0000, 0.1088, 0.6651, 1.0000, 1.0000, 0.9996, 0.9586, 0.9685, 0.9840],
    [0.1012, 0.0515, 0.0000, 0.0000, 0.0000, 0.0000, 0.8325, 1.0149, 1.0149, 1.0149],
    [0.0000, 0.0000, 0.0273, 0.7937, 1.0000, 0.9418, 0.1719, 0.0000, 0.0000, 0.0025],
    [1.0000, 1.0000, 0.8916, 0.3323, 0.0000, 0.0000, 0.0003, 0.0369, 0.0483, 0.0496],
];

/// Index of each basis spectrum in [`basis_at`]'s result.
pub const WHITE: usize = 0;
/// Cyan.
pub const CYAN: usize = 1;
/// Magenta.
pub const MAGENTA: usize = 2;
/// Yellow.
pub const YELLOW: usize = 3;
/// Red.
pub const RED: usize = 4;
/// Green.
pub const GREEN: usize = 5;
/// Blue.
pub const BLUE: usize = 6;

/// The seven basis spectra at `lambda` nm.
#[must_use]
pub fn basis_at(lambda: f32) -> [f32; 7] {
    let x = ((lambda - 380.0) / (340.0 / 9.0)).clamp(0.0, 9.0);
    let i = (x as usize).min(8);
    let t = x - i as f32;
    let mut out = [0.0; 7];
    for (o, b) in out.iter_mut().zip(&BASIS) {
        *o = b[i] + (b[i + 1] - b[i]) * t;
    }
    out
}

/// Smits' weights of the basis spectra for `rgb`: s(λ) = Σ wₖ·basisₖ(λ). Only three
/// are non-zero.
#[must_use]
pub fn weights(rgb: [f32; 3]) -> [f32; 7] {
    let [r, g, b] = rgb;
    let mut w = [0.0; 7];
    if r <= g && r <= b {
        w[WHITE] = r;
        if g <= b {
            w[CYAN] = g - r;
            w[BLUE] = b - g;
        } else {
            w[CYAN] = b - r;
            w[GREEN] = g - b;
        }
    } else if g <= r && g <= b {
        w[WHITE] = g;
        if r <= b {
            w[MAGENTA] = r - g;
            w[BLUE] = b - r;
        } else {
            w[MAGENTA] = b - g;
            w[RED] = r - b;
        }
    } else {
        w[WHITE] = b;
        if r <= g {
            w[YELLOW] = r - b;
            w[GREEN] = g - r;
        } else {
            w[YELLOW] = g - b;
            w[RED] = r - g;
        }
    }
    w
}

/// s(λ) of `rgb` at one wavelength (for tests and one-off use; the integrator
/// precomputes [`basis_at`] per wavelength).
#[must_use]
pub fn rgb_to_spectrum(rgb: [f32; 3], lambda: f32) -> f32 {
    let b = basis_at(lambda);
    weights(rgb).iter().zip(b).map(|(w, b)| w * b).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::cie::{D65_SCALE, cmf, d65, integrate, xyz_to_linear_srgb};
    use glam::Vec3;

    /// RGB reflectance → spectrum → XYZ under D65 → RGB.
    fn round_trip(rgb: [f32; 3]) -> Vec3 {
        xyz_to_linear_srgb(integrate(|l| cmf(l) * d65(l) * *D65_SCALE * rgb_to_spectrum(rgb, l)))
    }

    #[test]
    fn white_and_greys_are_flat() {
        for l in [360.0, 400.0, 555.0, 700.0, 830.0] {
            assert!((rgb_to_spectrum([1.0; 3], l) - 1.0).abs() < 1e-3);
            assert!((rgb_to_spectrum([0.25; 3], l) - 0.25).abs() < 1e-3);
        }
        let w = round_trip([1.0; 3]);
        assert!((w - Vec3::ONE).abs().max_element() < 2e-3, "white → {w}");
    }

    #[test]
    fn colours_round_trip_within_a_few_percent() {
        // Smits' basis was fitted for his own CIE data; with the 1931 table and D65 the
        // saturated primaries come back within ~0.1 absolute, mixed colours closer.
        for (rgb, tol) in [
            ([1.0, 0.0, 0.0], 0.15),
            ([0.0, 1.0, 0.0], 0.15),
            ([0.0, 0.0, 1.0], 0.15),
            ([0.8, 0.6, 0.3], 0.06),
            ([0.2, 0.5, 0.7], 0.06),
        ] {
            let out = round_trip(rgb);
            let err = (out - Vec3::from(rgb)).abs().max_element();
            assert!(err < tol, "{rgb:?} → {out}: error {err}");
        }
    }

    #[test]
    fn weights_are_linear_in_the_colour() {
        let a = weights([0.2, 0.5, 0.7]);
        let b = weights([0.4, 1.0, 1.4]);
        for k in 0..7 {
            assert!((2.0 * a[k] - b[k]).abs() < 1e-6);
        }
        assert_eq!(weights([0.3; 3])[WHITE], 0.3);
    }
}
