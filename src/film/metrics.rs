//! Image error metrics: how far a render is from a reference render of the same scene.
//!
//! * [`rmse`]: root-mean-square error of linear radiance over all pixels and channels,
//!   √(Σ (x − r)² / 3N).
//! * [`rel_mse`]: relative mean-square error, Σ (x − r)² / (r² + ε) / 3N with
//!   ε = [`REL_MSE_EPSILON`] (the form pbrt-v4's `imgtool` and the denoising literature
//!   use): errors in dark regions weigh as much as in bright ones.
//! * [`flip`]: the LDR-ꟻLIP perceptual error per pixel, in [0, 1] (P. Andersson, J. Nilsson,
//!   T. Akenine-Möller, M. Oskarsson, K. Åström, M. D. Fairchild, "FLIP: A Difference
//!   Evaluator for Alternating Images", HPG 2020), through NVIDIA's implementation (crate
//!   `nv-flip`), on the 8-bit sRGB images the PNG output would show, at the default
//!   viewing condition of [`FLIP_PIXELS_PER_DEGREE`].
//! * Visible error: the fraction of pixels whose ꟻLIP value is at least
//!   [`VISIBLE_FLIP`].
//!
//! [`compare`] computes all of them at once.

use super::Film;
use crate::{Error, Result};

/// The ε of [`rel_mse`]'s denominator r² + ε.
pub const REL_MSE_EPSILON: f64 = 1e-2;

/// Pixels per degree of visual angle for ꟻLIP: a 0.7 m wide 4K monitor seen from 0.7 m (≈ 67).
pub const FLIP_PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// A pixel's error counts as visible when its ꟻLIP value is at least this: a tenth of
/// the largest perceived difference (black against white).
pub const VISIBLE_FLIP: f32 = 0.1;

/// All the metrics of one comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageError {
    /// [`rmse`].
    pub rmse: f64,
    /// [`rel_mse`].
    pub rel_mse: f64,
    /// Mean of the per-pixel ꟻLIP values ([`flip`]).
    pub flip_mean: f64,
    /// Fraction of pixels with ꟻLIP ≥ [`VISIBLE_FLIP`].
    pub visible_fraction: f64,
}

fn check_sizes(test: &Film, reference: &Film) -> Result<()> {
    if (test.width(), test.height()) == (reference.width(), reference.height()) {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "cannot compare a {}×{} image with a {}×{} reference",
            test.width(),
            test.height(),
            reference.width(),
            reference.height()
        )))
    }
}

/// Sum over pixels and channels of `f(x, r)`, in f64.
fn channel_sum(test: &Film, reference: &Film, f: impl Fn(f64, f64) -> f64) -> f64 {
    test.pixels()
        .iter()
        .zip(reference.pixels())
        .flat_map(|(x, r)| (0..3).map(move |c| (f64::from(x[c]), f64::from(r[c]))))
        .map(|(x, r)| f(x, r))
        .sum()
}

/// Root-mean-square error of linear radiance over all pixels and channels.
///
/// # Errors
/// [`Error::Invalid`] when the sizes differ.
pub fn rmse(test: &Film, reference: &Film) -> Result<f64> {
    check_sizes(test, reference)?;
    let n = 3.0 * test.pixels().len() as f64;
    Ok((channel_sum(test, reference, |x, r| (x - r) * (x - r)) / n).sqrt())
}

/// Relative mean-square error: mean over pixels and channels of (x − r)² / (r² + ε),
/// ε = [`REL_MSE_EPSILON`].
///
/// # Errors
/// [`Error::Invalid`] when the sizes differ.
pub fn rel_mse(test: &Film, reference: &Film) -> Result<f64> {
    check_sizes(test, reference)?;
    let n = 3.0 * test.pixels().len() as f64;
    Ok(channel_sum(test, reference, |x, r| (x - r) * (x - r) / (r * r + REL_MSE_EPSILON)) / n)
}

/// The LDR-ꟻLIP error of every pixel (row-major from the top), each in [0, 1], between
/// the sRGB 8-bit encodings ([`Film::to_srgb8`]) of `test` and `reference`.
///
/// # Errors
/// [`Error::Invalid`] when the sizes differ.
pub fn flip(test: &Film, reference: &Film) -> Result<Vec<f32>> {
    check_sizes(test, reference)?;
    let (w, h) = (test.width(), test.height());
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &test.to_srgb8());
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &reference.to_srgb8());
    Ok(nv_flip::flip(r, t, FLIP_PIXELS_PER_DEGREE).to_vec())
}

/// Every metric of `test` against `reference`.
///
/// # Errors
/// [`Error::Invalid`] when the sizes differ.
pub fn compare(test: &Film, reference: &Film) -> Result<ImageError> {
    let map = flip(test, reference)?;
    let n = map.len() as f64;
    Ok(ImageError {
        rmse: rmse(test, reference)?,
        rel_mse: rel_mse(test, reference)?,
        flip_mean: map.iter().map(|&e| f64::from(e)).sum::<f64>() / n,
        visible_fraction: map.iter().filter(|&&e| e >= VISIBLE_FLIP).count() as f64 / n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    fn uniform(w: u32, h: u32, c: Rgb) -> Film {
        let mut f = Film::new(w, h);
        for y in 0..h {
            for x in 0..w {
                f.set_pixel(x, y, c);
            }
        }
        f
    }

    #[test]
    fn identical_images_have_no_error() {
        let mut a = uniform(24, 16, Rgb::new(0.2, 0.5, 0.9));
        a.set_pixel(3, 4, Rgb::new(4.0, 0.0, 1.0));
        let e = compare(&a, &a).unwrap();
        assert_eq!(e, ImageError { rmse: 0.0, rel_mse: 0.0, flip_mean: 0.0, visible_fraction: 0.0 });
    }

    #[test]
    fn constant_offset_gives_the_analytic_rmse_and_rel_mse() {
        let r = uniform(8, 8, Rgb::splat(0.5));
        let x = uniform(8, 8, Rgb::splat(0.75));
        // (0.25)² in every channel: RMSE 0.25; relMSE 0.0625 / (0.25 + 0.01).
        assert!((rmse(&x, &r).unwrap() - 0.25).abs() < 1e-12);
        assert!((rel_mse(&x, &r).unwrap() - 0.0625 / 0.26).abs() < 1e-12);
    }

    #[test]
    fn one_wrong_pixel_counts_once() {
        let r = uniform(10, 10, Rgb::ZERO);
        let mut x = r.clone();
        x.set_pixel(7, 2, Rgb::new(3.0, 0.0, 0.0));
        // One channel of 300 is off by 3: MSE 9/300.
        assert!((rmse(&x, &r).unwrap() - (9.0f64 / 300.0).sqrt()).abs() < 1e-12);
        assert!((rel_mse(&x, &r).unwrap() - 9.0 / 0.01 / 300.0).abs() < 1e-9);
    }

    #[test]
    fn black_against_white_is_the_largest_perceptual_error() {
        let black = uniform(32, 32, Rgb::ZERO);
        let white = uniform(32, 32, Rgb::ONE);
        let e = compare(&white, &black).unwrap();
        assert!(e.flip_mean > 0.9, "{e:?}");
        assert_eq!(e.visible_fraction, 1.0);
        // Brighter than white looks the same as white once encoded to 8-bit sRGB.
        let e = compare(&uniform(32, 32, Rgb::splat(2.0)), &white).unwrap();
        assert_eq!((e.flip_mean, e.visible_fraction), (0.0, 0.0));
        assert!((e.rmse - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_visible_spot_covers_a_small_fraction() {
        let r = uniform(64, 64, Rgb::splat(0.18));
        let mut x = r.clone();
        for y in 30..34 {
            for xx in 30..34 {
                x.set_pixel(xx, y, Rgb::ONE);
            }
        }
        let e = compare(&x, &r).unwrap();
        // The 16 white pixels are visible; ꟻLIP's spatial filters and edge detector add a
        // halo (80 pixels in all here), within the 12×12 pixels around the spot.
        let visible = e.visible_fraction * 4096.0;
        assert!((16.0..=144.0).contains(&visible), "{visible} visible pixels");
        let map = flip(&x, &r).unwrap();
        assert_eq!(map[0], 0.0);
        assert!(map[32 * 64 + 32] >= VISIBLE_FLIP);
    }

    #[test]
    fn sizes_must_match() {
        let e = compare(&Film::new(4, 3), &Film::new(3, 4)).unwrap_err().to_string();
        assert!(e.contains("4×3") && e.contains("3×4"), "{e}");
    }
}
