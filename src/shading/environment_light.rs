//! The environment as a light: directions to sample it from a shading point, each
//! with the weight 1/pdf(ω) of its estimate of the irradiance it gives.
//!
//! * A constant environment is sampled cosine-weighted about the shading normal
//!   (pdf = cosθ/π): a Lambertian surface under it then gets exactly ρ·L from every
//!   sample that is not shadowed, with no variance from the sampling.
//! * An image is sampled by a piecewise-constant 2D distribution over its texels
//!   (pbrt-v4 `PiecewiseConstant2D`; M. Pharr, W. Jakob, G. Humphreys, *Physically
//!   Based Rendering*, 4th ed., §A.5.6): a row by its marginal, a column by the row's
//!   conditional, each texel weighted by the largest luminance of it and its eight
//!   neighbours (what bilinear lookups within it can reach: next to a bright sun, a
//!   texel's own value gave L/pdf ratios 60 times the typical and a 7% error from 1024
//!   samples) times sinθ (the solid angle of an equirectangular texel), so
//!   pdf(ω) = pdf(u, v)/(2π² sinθ). The distribution is
//!   built on the finest mip level at most [`MAX_DISTRIBUTION_WIDTH`] wide (its texels
//!   are the averages of the full image's); the radiance of a sampled direction is
//!   looked up at full resolution. Every texel's weight is floored at
//!   [`FLOOR`] of the mean luminance, so that no direction with radiance has zero
//!   density (the estimate stays unbiased where a dark texel borders a bright one).

use glam::{Vec2, Vec3};

use super::area_light::basis;
use super::environment::{EnvironmentMap, equirect_direction};
use crate::color::luminance;

/// Directions per shading point unless the scene says otherwise.
pub const DEFAULT_ENVIRONMENT_SAMPLES: u32 = 16;

/// Widest mip level the sampling distribution is built on (its height is half).
pub const MAX_DISTRIBUTION_WIDTH: u32 = 1024;

/// Each texel's weight is at least this share of the mean luminance.
pub const FLOOR: f32 = 1e-3;

/// The bytes the distribution of a `width`×`height` map takes ([`EnvironmentLight::bytes`]).
#[must_use]
pub fn planned_bytes(width: u32, height: u32) -> u64 {
    let (mut w, mut h) = (u64::from(width.max(1)), u64::from(height.max(1)));
    while w > u64::from(MAX_DISTRIBUTION_WIDTH) {
        // As the mip pyramid halves (rounding down, at least 1).
        (w, h) = ((w / 2).max(1), (h / 2).max(1));
    }
    4 * (w * h + (w + 1) * h + h + 1)
}

/// Index of the interval of the non-decreasing `cdf` (first 0, last 1) that holds `u`,
/// and where in it `u` lies (0 to 1).
fn find(cdf: &[f32], u: f32) -> (usize, f32) {
    let last = cdf.len() - 2;
    let i = cdf.partition_point(|&c| c <= u).saturating_sub(1).min(last);
    let span = cdf[i + 1] - cdf[i];
    let t = if span > 0.0 { ((u - cdf[i]) / span).clamp(0.0, 1.0) } else { 0.5 };
    (i, t)
}

/// Running sums of `f` normalised to end at 1 (and the sum).
fn cdf_of(f: &[f32]) -> (Vec<f32>, f64) {
    let mut cdf = Vec::with_capacity(f.len() + 1);
    let mut sum = 0.0f64;
    cdf.push(0.0);
    for &x in f {
        sum += f64::from(x);
        cdf.push(sum as f32);
    }
    let inv = if sum > 0.0 { 1.0 / sum } else { 0.0 };
    for c in &mut cdf {
        *c = (f64::from(*c) * inv) as f32;
    }
    if let Some(last) = cdf.last_mut() {
        *last = 1.0;
    }
    (cdf, sum)
}

/// A piecewise-constant distribution over `width`×`height` cells of [0, 1]².
#[derive(Clone, Debug)]
struct Distribution2D {
    width: usize,
    height: usize,
    /// Cell weights, row-major.
    f: Vec<f32>,
    /// Per row, its conditional CDF (width + 1 entries).
    conditional: Vec<f32>,
    /// The rows' marginal CDF (height + 1 entries).
    marginal: Vec<f32>,
    /// The mean of `f`: pdf(u, v) = f/mean.
    mean: f32,
}

impl Distribution2D {
    fn new(width: usize, height: usize, f: Vec<f32>) -> Self {
        let mut conditional = Vec::with_capacity((width + 1) * height);
        let mut rows = Vec::with_capacity(height);
        for row in f.chunks(width) {
            let (cdf, sum) = cdf_of(row);
            conditional.extend(cdf);
            rows.push(sum as f32);
        }
        let (marginal, total) = cdf_of(&rows);
        let mean = (total / (width * height) as f64) as f32;
        Distribution2D { width, height, f, conditional, marginal, mean }
    }

    /// The point for `u` in [0, 1)² and its density pdf(u, v) over [0, 1]².
    fn sample(&self, u: (f32, f32)) -> (Vec2, f32) {
        let (row, dv) = find(&self.marginal, u.0);
        let cdf = &self.conditional[row * (self.width + 1)..(row + 1) * (self.width + 1)];
        let (col, du) = find(cdf, u.1);
        let pdf = self.f[row * self.width + col] / self.mean;
        let p = Vec2::new((col as f32 + du) / self.width as f32, (row as f32 + dv) / self.height as f32);
        (p, pdf)
    }

    /// pdf(u, v) at a point of [0, 1]² (u wrapping).
    fn pdf(&self, p: Vec2) -> f32 {
        let col = ((p.x.rem_euclid(1.0) * self.width as f32) as usize).min(self.width - 1);
        let row = ((p.y * self.height as f32).max(0.0) as usize).min(self.height - 1);
        self.f[row * self.width + col] / self.mean
    }

    fn bytes(&self) -> u64 {
        4 * (self.f.len() + self.conditional.len() + self.marginal.len()) as u64
    }
}

/// A direction toward the environment and its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvironmentSample {
    /// Unit direction from the shading point.
    pub wi: Vec3,
    /// 1/pdf(ωᵢ) (sr).
    pub weight: f32,
}

/// An environment ready to light surfaces: its sampling distribution (none for a
/// constant colour, sampled about the normal) and the shadow rays per shading point.
#[derive(Clone, Debug)]
pub struct EnvironmentLight {
    distribution: Option<Distribution2D>,
    /// sin and cos of the map's rotation.
    turn: (f32, f32),
    /// Directions per shading point.
    pub samples: u32,
}

impl EnvironmentLight {
    /// The light of `map`, sampled `samples` times per shading point.
    #[must_use]
    pub fn new(map: &EnvironmentMap, samples: u32) -> Self {
        let distribution = map.image().map(|m| {
            let level = (0..m.levels()).find(|&l| m.level_size(l).is_some_and(|(w, _)| w <= MAX_DISTRIBUTION_WIDTH));
            let level = level.unwrap_or(m.levels() - 1);
            let (w, h) = m.level_size(level).unwrap_or((1, 1));
            let texel = |x: u32, y: u32| luminance(m.texel(level, x, y).unwrap_or_default().truncate()).max(0.0);
            // The largest luminance of each texel and its eight neighbours (u wrapping,
            // v clamped): a bound on the bilinear radiance anywhere in the texel, so
            // that L/pdf stays bounded beside a bright texel.
            let lum: Vec<f32> = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| {
                    let mut most = 0.0f32;
                    for dy in [-1i64, 0, 1] {
                        let yy = (i64::from(y) + dy).clamp(0, i64::from(h) - 1) as u32;
                        for dx in [-1i64, 0, 1] {
                            let xx = (i64::from(x) + dx).rem_euclid(i64::from(w)) as u32;
                            most = most.max(texel(xx, yy));
                        }
                    }
                    most
                })
                .collect();
            let mean = lum.iter().map(|&l| f64::from(l)).sum::<f64>() / lum.len() as f64;
            let floor = (f64::from(FLOOR) * mean).max(f64::from(f32::MIN_POSITIVE)) as f32;
            let f = lum
                .iter()
                .enumerate()
                .map(|(i, &l)| {
                    let theta = std::f32::consts::PI * ((i / w as usize) as f32 + 0.5) / h as f32;
                    (l + floor) * theta.sin()
                })
                .collect();
            Distribution2D::new(w as usize, h as usize, f)
        });
        EnvironmentLight { distribution, turn: map.turn(), samples: samples.max(1) }
    }

    /// Bytes its distribution takes (0 for a constant environment).
    #[must_use]
    pub fn bytes(&self) -> u64 {
        self.distribution.as_ref().map_or(0, Distribution2D::bytes)
    }

    /// A direction for the stratified point `u` from a point of shading normal `ns`.
    #[must_use]
    pub fn sample(&self, ns: Vec3, u: (f32, f32)) -> Option<EnvironmentSample> {
        let Some(dist) = &self.distribution else {
            // Cosine-weighted about ns: pdf = cosθ/π.
            let r = u.0.sqrt();
            let phi = std::f32::consts::TAU * u.1;
            let cos = (1.0 - u.0).max(0.0).sqrt();
            if cos <= 1e-6 {
                return None;
            }
            let (t, b) = basis(ns);
            let wi = r * phi.cos() * t + r * phi.sin() * b + cos * ns;
            return Some(EnvironmentSample { wi, weight: std::f32::consts::PI / cos });
        };
        let (p, pdf_uv) = dist.sample(u);
        let theta = std::f32::consts::PI * p.y;
        let sin = theta.sin();
        if pdf_uv <= 0.0 || sin <= 1e-7 {
            return None;
        }
        let m = equirect_direction(p);
        // The map's direction m is seen along R_y(θ)·m.
        let (s, c) = self.turn;
        let wi = Vec3::new(c * m.x + s * m.z, m.y, -s * m.x + c * m.z);
        let weight = 2.0 * std::f32::consts::PI * std::f32::consts::PI * sin / pdf_uv;
        weight.is_finite().then_some(EnvironmentSample { wi, weight })
    }

    /// pdf(ω) of a world direction `d` under an image's distribution (`None` for a
    /// constant environment, whose density depends on the normal): for tests.
    #[must_use]
    pub fn pdf(&self, d: Vec3) -> Option<f32> {
        let dist = self.distribution.as_ref()?;
        let (s, c) = self.turn;
        let m = Vec3::new(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
        let uv = super::environment::equirect_uv(m);
        let sin = (std::f32::consts::PI * uv.y).sin();
        Some(dist.pdf(uv) / (2.0 * std::f32::consts::PI * std::f32::consts::PI * sin))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdf_lookup_finds_the_interval_and_the_offset() {
        let (cdf, sum) = cdf_of(&[1.0, 0.0, 3.0]);
        assert_eq!(cdf, [0.0, 0.25, 0.25, 1.0]);
        assert_eq!(sum, 4.0);
        assert_eq!(find(&cdf, 0.0), (0, 0.0));
        assert_eq!(find(&cdf, 0.125), (0, 0.5));
        // The empty cell is never chosen.
        assert_eq!(find(&cdf, 0.25), (2, 0.0));
        assert_eq!(find(&cdf, 0.625), (2, 0.5));
        assert_eq!(find(&cdf, 0.999_999_94).0, 2);
    }

    #[test]
    fn distribution_samples_cells_in_proportion_to_their_weight() {
        let d = Distribution2D::new(2, 2, vec![1.0, 3.0, 0.0, 4.0]);
        let mut counts = [0usize; 4];
        let n = 64;
        for i in 0..n {
            for j in 0..n {
                let (p, pdf) = d.sample(((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32));
                let cell = (p.y * 2.0) as usize * 2 + (p.x * 2.0) as usize;
                counts[cell] += 1;
                assert_eq!(pdf, d.pdf(p), "the density of where it lands");
            }
        }
        let total = (n * n) as f32;
        for (c, want) in counts.iter().zip([1.0 / 8.0, 3.0 / 8.0, 0.0, 4.0 / 8.0]) {
            assert!((*c as f32 / total - want).abs() < 1.0 / n as f32, "{counts:?}");
        }
        // The density integrates to one: the mean of f/mean is 1.
        assert_eq!(d.pdf(Vec2::new(0.75, 0.75)), 2.0);
    }
}
