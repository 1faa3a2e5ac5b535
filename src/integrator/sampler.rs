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

/// Which of its N wavelengths sample `k` of a pixel's `n2` samples makes its hero
/// (the one a dispersive refraction keeps), from the pixel's random `first` in 0..N.
///
/// Sample k's wavelengths are the points m = k + n²·i (i = 0..N−1) of the pixel's
/// n²·N stratified ones (see [`super::tiles`]). Its hero is i = (first + c_k) mod N,
/// uniform over the N for every k, so each hero is uniform over the spectrum. The
/// offsets c_k spread the pixel's heroes over the whole spectrum: c_k = k when N < n²
/// (N strata of the spectrum, n²/N heroes each), c_k = ⌊k·N/n²⌋ when N ≥ n² (n²
/// strata, one hero each). With c_k = k for all N, the heroes of 16 samples at 64
/// wavelengths had stayed in one quarter of the spectrum, so the dispersed colours of
/// a pixel came from a random quarter of it.
#[must_use]
pub fn hero_index(k: usize, n2: usize, n: usize, first: usize) -> usize {
    let offset = if n < n2 { k } else { k * n / n2 };
    (first + offset) % n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heroes_are_stratified_over_the_spectrum() {
        // Position of sample k's hero in [0, 1): (k + n²·i)/(n²·N), up to the jitter.
        for (n2, n) in [(1, 16), (4, 4), (4, 8), (9, 3), (16, 4), (16, 8), (16, 16), (16, 32), (16, 64), (4, 64)] {
            for first in [0, 1, n / 2, n - 1] {
                let strata = n2.min(n);
                let mut count = vec![0; strata];
                for k in 0..n2 {
                    let i = hero_index(k, n2, n, first);
                    assert!(i < n);
                    let position = (k + n2 * i) as f64 / (n2 * n) as f64;
                    count[(position * strata as f64) as usize] += 1;
                }
                assert!(count.iter().all(|&c| c == n2 / strata), "n² {n2}, N {n}, first {first}: {count:?}");
            }
        }
        // Every index is a hero equally often over the random start.
        for (n2, n, k) in [(16, 64, 5), (16, 4, 7)] {
            let mut seen: Vec<usize> = (0..n).map(|f| hero_index(k, n2, n, f)).collect();
            seen.sort_unstable();
            assert_eq!(seen, (0..n).collect::<Vec<_>>());
        }
    }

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
