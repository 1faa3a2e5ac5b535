//! Pixel sampling: n×n stratified, jittered sub-pixel positions, n = ⌈√spp⌉, averaged
//! with a box filter (each sample weighs 1/n²).
//!
//! Sample (i, j) of pixel (x, y) lies at (x + (i + ξ₁)/n, y + (j + ξ₂)/n), ξ uniform in
//! [0, 1) from a [`SplitMix64`] seeded with the pixel's index y·W + x, so every render
//! of a scene is the same, whatever the thread count or tile order.

use crate::geom::SplitMix64;

/// Strata per axis for `spp` samples per pixel: n = ⌈√spp⌉ (at least 1).
#[must_use]
pub fn strata(spp: u32) -> u32 {
    let mut n = (f64::from(spp.max(1))).sqrt() as u32;
    while n * n < spp {
        n += 1;
    }
    n.max(1)
}

/// The n² jittered sample positions of pixel (`x`, `y`) of an image `width` wide, in
/// film coordinates (pixels), row by row of strata.
pub fn pixel_samples(x: u32, y: u32, width: u32, n: u32) -> impl Iterator<Item = (f32, f32)> {
    let mut rng = SplitMix64(u64::from(y) * u64::from(width) + u64::from(x));
    let inv = 1.0 / n as f32;
    (0..n * n).map(move |k| {
        let (i, j) = (k % n, k / n);
        let (u, v) = (rng.next_f32(), rng.next_f32());
        // Keep jittered positions strictly inside the stratum (and the pixel).
        let sx = ((i as f32 + u) * inv).min(1.0 - f32::EPSILON);
        let sy = ((j as f32 + v) * inv).min(1.0 - f32::EPSILON);
        (x as f32 + sx, y as f32 + sy)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strata_round_up_to_a_square() {
        assert_eq!([0, 1, 2, 4, 5, 9, 10, 16, 17].map(strata), [1, 1, 2, 2, 3, 3, 4, 4, 5]);
    }

    #[test]
    fn one_sample_per_stratum_inside_the_pixel() {
        let n = 4;
        let samples: Vec<_> = pixel_samples(7, 3, 10, n).collect();
        assert_eq!(samples.len(), 16);
        for (k, &(sx, sy)) in samples.iter().enumerate() {
            let (i, j) = (k as u32 % n, k as u32 / n);
            let (fx, fy) = (sx - 7.0, sy - 3.0);
            assert!(fx >= i as f32 / 4.0 && fx < (i + 1) as f32 / 4.0, "x of sample {k}: {fx}");
            assert!(fy >= j as f32 / 4.0 && fy < (j + 1) as f32 / 4.0, "y of sample {k}: {fy}");
        }
    }

    #[test]
    fn samples_are_seeded_by_pixel() {
        let a: Vec<_> = pixel_samples(1, 2, 10, 2).collect();
        assert_eq!(a, pixel_samples(1, 2, 10, 2).collect::<Vec<_>>());
        let b: Vec<_> = pixel_samples(2, 2, 10, 2).collect();
        assert_ne!(
            a.iter().map(|s| s.0.fract()).collect::<Vec<_>>(),
            b.iter().map(|s| s.0.fract()).collect::<Vec<_>>()
        );
    }
}
