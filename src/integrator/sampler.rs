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

/// The wavelengths of a pixel's n² camera samples in spectral transport, N each: a
/// rotated regular grid of n²·N points over the spectrum, in which every sample's
/// hero (the wavelength a dispersive refraction keeps, [`Self::hero`]) has a stratum
/// of width 1/n² to itself.
///
/// Sample k's hero sits at u_k = frac(ρ + m_k/(n²N)) and its other wavelengths at
/// frac(u_k + i/N) ([`crate::shading::spectrum::Wavelengths::sample`]), so its N
/// wavelengths are the grid points m_k + n²·i: the residue class of m_k mod n². With
/// σ(k) the stratum of sample k (a random permutation of 0..n², seeded per pixel, so
/// that a sample's wavelengths do not depend on where in the pixel it lies) and
/// g = gcd(N, n²), m_k = σ(k)·N + ⌊σ(k)·g/n²⌋:
///
/// * m_k lies in [σ(k)·N, (σ(k) + 1)·N), so the pixel's heroes are one per 1/n² of
///   the spectrum, for every n² and N (N < n² included);
/// * the m_k are distinct mod n² (σ(k)·N mod n² takes each multiple of g for g values
///   of σ(k), which ⌊σ(k)·g/n²⌋ tells apart), so the pixel's n²·N wavelengths are the
///   whole grid, each point once;
/// * ρ is uniform in [0, 1), so every wavelength of every sample is uniform over
///   360–830 nm (the estimate is unbiased).
///
/// The earlier rule (wavelengths stratified over n²N, the hero picked by an offset)
/// left strata of the spectrum without a hero unless N ≡ 1 (mod n²): for 9 spp and
/// N = 16, counts such as [2,1,0,1,2,0,1,1,1].
#[derive(Clone, Debug, Default)]
pub struct SpectralStrata {
    n2: usize,
    n: usize,
    g: usize,
    rho: f64,
    stratum: Vec<u32>,
}

impl SpectralStrata {
    /// The strata of pixel `index` (y·W + x) for `n2` samples of `n` wavelengths each
    /// (both at least 1), reusing this one's storage.
    pub fn reset(&mut self, index: u64, n2: usize, n: usize) {
        let (n2, n) = (n2.max(1), n.max(1));
        let mut rng = SplitMix64(index ^ 0x5EC7_0000_0000_0000);
        (self.n2, self.n, self.g, self.rho) = (n2, n, gcd(n, n2), rng.next_f64());
        self.stratum.clear();
        self.stratum.extend(0..n2 as u32);
        // Fisher–Yates.
        for i in (1..n2).rev() {
            let j = (rng.next_u64() % (i as u64 + 1)) as usize;
            self.stratum.swap(i, j);
        }
    }

    /// m_k: the grid point of sample `k`'s hero, in 0..n²N before the rotation.
    #[must_use]
    pub fn hero_cell(&self, k: usize) -> usize {
        let s = self.stratum[k % self.n2] as usize;
        s * self.n + s * self.g / self.n2
    }

    /// u_k in [0, 1): where sample `k`'s hero lies in the spectrum (0 for 360 nm, 1 for
    /// 830 nm).
    #[must_use]
    pub fn hero(&self, k: usize) -> f32 {
        let x = self.rho + self.hero_cell(k) as f64 / (self.n2 * self.n) as f64;
        let f = if x >= 1.0 { x - 1.0 } else { x };
        (f as f32).min(1.0 - f32::EPSILON)
    }
}

/// Greatest common divisor.
fn gcd(mut a: usize, mut b: usize) -> usize {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heroes_are_stratified_over_the_spectrum_for_every_spp_and_n() {
        let mut strata_of = SpectralStrata::default();
        for spp in 1..=64u32 {
            let n2 = (strata(spp) * strata(spp)) as usize;
            for n in [1, 3, 4, 8, 10, 16, 32, 64] {
                for pixel in [0, 1, 77, 123_456] {
                    strata_of.reset(pixel, n2, n);
                    // One hero per 1/n² of the spectrum, before and after the rotation.
                    let mut heroes = vec![0; n2];
                    let mut rotated = vec![0; n2];
                    let mut cells = vec![0; n2 * n];
                    for k in 0..n2 {
                        let m = strata_of.hero_cell(k);
                        assert!(m < n2 * n);
                        heroes[m / n] += 1;
                        let u = f64::from(strata_of.hero(k));
                        assert!((0.0..1.0).contains(&u));
                        // Rotated by ρ, the strata are those shifted by ρ·n².
                        // (1e-6 covers the rounding of u to f32, far below 1/(n²N).)
                        let shifted = (u - strata_of.rho + 1e-6).rem_euclid(1.0);
                        rotated[((shifted * n2 as f64) as usize).min(n2 - 1)] += 1;
                        // Sample k's N wavelengths are the grid points m + n²·i.
                        for i in 0..n {
                            cells[(m + n2 * i) % (n2 * n)] += 1;
                        }
                    }
                    let what = format!("spp {spp} (n² {n2}), N {n}, pixel {pixel}");
                    assert!(heroes.iter().all(|&c| c == 1), "{what}: heroes per stratum {heroes:?}");
                    assert!(rotated.iter().all(|&c| c == 1), "{what}: rotated {rotated:?}");
                    assert!(cells.iter().all(|&c| c == 1), "{what}: a wavelength twice or never");
                }
            }
        }
    }

    #[test]
    fn every_hero_is_uniform_over_the_spectrum() {
        // Over pixels, sample k's hero (and so every wavelength) is uniform: its
        // histogram over 10 bins of the spectrum is flat within 5σ.
        let (n2, n, pixels) = (9, 16, 20_000);
        let mut strata_of = SpectralStrata::default();
        for k in [0, 4, 8] {
            let mut bins = [0u32; 10];
            for p in 0..pixels {
                strata_of.reset(p, n2, n);
                bins[(strata_of.hero(k) * 10.0) as usize] += 1;
            }
            let expected = pixels as f64 / 10.0;
            let sigma = (expected * 0.9).sqrt();
            for (b, &c) in bins.iter().enumerate() {
                assert!((f64::from(c) - expected).abs() < 5.0 * sigma, "sample {k}, bin {b}: {c} of {pixels}");
            }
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
