//! Perlin's improved noise (K. Perlin, "Improving Noise", SIGGRAPH 2002, and his
//! reference Java implementation), with fBm and turbulence built on it.
//!
//! noise(p) interpolates, with the quintic fade 6t⁵ − 15t⁴ + 10t³, the dot products of
//! the offsets to the 8 corners of p's unit lattice cell with pseudo-random gradients
//! picked from the 12 cube-edge directions by Perlin's permutation table. It is 0 at
//! every lattice point and lies in about [−1, 1]. The arithmetic is in f64 as in the
//! reference, so the values match it to the last bits (see the tests).

use glam::Vec3;

/// Perlin's permutation of 0..=255.
const PERMUTATION: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69, 142, 8, 99, 37, 240,
    21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219, 203, 117, 35, 11, 32, 57, 177, 33, 88,
    237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175, 74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83,
    111, 229, 122, 60, 211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216,
    80, 73, 209, 76, 132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173, 186,
    3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206, 59, 227, 47, 16, 58, 17,
    182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163, 70, 221, 153, 101, 155, 167, 43, 172, 9, 129,
    22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238,
    210, 144, 12, 191, 179, 162, 241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184,
    84, 204, 176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141, 128, 195,
    78, 66, 215, 61, 156, 180,
];

#[inline]
fn perm(i: usize) -> usize {
    PERMUTATION[i & 255] as usize
}

#[inline]
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[inline]
fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// The gradient picked by the low 4 bits of `hash`, dotted with (x, y, z).
#[inline]
fn grad(hash: usize, x: f64, y: f64, z: f64) -> f64 {
    let h = hash & 15;
    let u = if h < 8 { x } else { y };
    let v = if h < 4 {
        y
    } else if h == 12 || h == 14 {
        x
    } else {
        z
    };
    (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
}

/// Improved noise at (x, y, z), in f64 like the reference implementation.
#[must_use]
pub fn noise3(x: f64, y: f64, z: f64) -> f64 {
    let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
    // The cell's lattice corner, wrapped to 0..=255 (two's complement & 255 as in Java).
    let (xi, yi, zi) = ((fx as i64 & 255) as usize, (fy as i64 & 255) as usize, (fz as i64 & 255) as usize);
    let (x, y, z) = (x - fx, y - fy, z - fz);
    let (u, v, w) = (fade(x), fade(y), fade(z));
    let a = perm(xi) + yi;
    let (aa, ab) = (perm(a) + zi, perm(a + 1) + zi);
    let b = perm(xi + 1) + yi;
    let (ba, bb) = (perm(b) + zi, perm(b + 1) + zi);
    lerp(
        w,
        lerp(
            v,
            lerp(u, grad(perm(aa), x, y, z), grad(perm(ba), x - 1.0, y, z)),
            lerp(u, grad(perm(ab), x, y - 1.0, z), grad(perm(bb), x - 1.0, y - 1.0, z)),
        ),
        lerp(
            v,
            lerp(u, grad(perm(aa + 1), x, y, z - 1.0), grad(perm(ba + 1), x - 1.0, y, z - 1.0)),
            lerp(u, grad(perm(ab + 1), x, y - 1.0, z - 1.0), grad(perm(bb + 1), x - 1.0, y - 1.0, z - 1.0)),
        ),
    )
}

/// Improved noise at `p` (about [−1, 1]).
#[inline]
#[must_use]
pub fn noise(p: Vec3) -> f32 {
    noise3(f64::from(p.x), f64::from(p.y), f64::from(p.z)) as f32
}

/// Fractional Brownian motion: Σᵢ 2⁻ⁱ·noise(2ⁱ·p), i = 0..octaves, divided by Σᵢ 2⁻ⁱ so
/// that it stays in about [−1, 1].
#[must_use]
pub fn fbm(p: Vec3, octaves: u32) -> f32 {
    let (mut sum, mut norm, mut amp, mut q) = (0.0, 0.0, 1.0, p);
    for _ in 0..octaves.max(1) {
        sum += amp * noise(q);
        norm += amp;
        amp *= 0.5;
        q *= 2.0;
    }
    sum / norm
}

/// Perlin's turbulence: Σᵢ 2⁻ⁱ·|noise(2ⁱ·p)|, i = 0..octaves, divided by Σᵢ 2⁻ⁱ (in [0, 1]).
#[must_use]
pub fn turbulence(p: Vec3, octaves: u32) -> f32 {
    let (mut sum, mut norm, mut amp, mut q) = (0.0, 0.0, 1.0, p);
    for _ in 0..octaves.max(1) {
        sum += amp * noise(q).abs();
        norm += amp;
        amp *= 0.5;
        q *= 2.0;
    }
    sum / norm
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values of Perlin's reference `ImprovedNoise.noise` (Java, doubles), as quoted by
    /// Rosetta Code's "Perlin noise" task and the ports checked against it.
    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is the reference's point, not π
    fn reproduces_the_reference_implementation() {
        assert_eq!(noise3(3.14, 42.0, 7.0), 0.136_919_958_784_000_12);
        assert_eq!(noise3(-4.20, 10.0, 6.0), 0.142_080_000_000_000_43);
        // Zero on the lattice, including negative and wrapped (≥ 256) cells.
        for p in [(0.0, 0.0, 0.0), (1.0, 2.0, 3.0), (-7.0, 300.0, -1.0), (256.0, 511.0, 1024.0)] {
            assert_eq!(noise3(p.0, p.1, p.2), 0.0, "{p:?}");
        }
        // Period 256 in every axis.
        assert_eq!(noise3(0.25, 0.5, 0.75), noise3(256.25, -511.5, 256.75));
        assert_ne!(noise3(0.25, 0.5, 0.75), 0.0);
    }

    #[test]
    fn centre_of_the_first_cell() {
        // At (½, ½, ½) the fade weights are all ½: the mean of the 8 corner gradients
        // dotted with (±½, ±½, ±½), which the permutation table fixes.
        let (x, y, z) = (0.5, 0.5, 0.5);
        let corners: f64 = (0..8)
            .map(|c| {
                let (i, j, k) = (c & 1, (c >> 1) & 1, (c >> 2) & 1);
                let h = perm(perm(perm(i) + j) + k);
                grad(h, x - i as f64, y - j as f64, z - k as f64)
            })
            .sum();
        assert_eq!(noise3(x, y, z), corners / 8.0);
    }

    #[test]
    fn fbm_and_turbulence_stay_in_range() {
        for i in 0..2000 {
            let p = Vec3::new(i as f32 * 0.173, i as f32 * 0.071 - 30.0, (i % 37) as f32 * 0.53);
            let (f, t) = (fbm(p, 6), turbulence(p, 6));
            assert!((-1.0..=1.0).contains(&f), "{p} {f}");
            assert!((0.0..=1.0).contains(&t), "{p} {t}");
        }
        assert_eq!(fbm(Vec3::new(0.3, 0.6, 0.9), 1), noise(Vec3::new(0.3, 0.6, 0.9)));
    }
}
