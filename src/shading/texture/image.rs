//! Decoded image textures: a mip pyramid of linear RGBA texels, sampled bilinearly
//! within a level and trilinearly across levels, with glTF's wrap modes.
//!
//! Decoding ([`super::decode`]) goes through the `image` crate. Colour textures (base
//! colour, emission, specular) are stored sRGB-encoded and decoded with the exact
//! IEC 61966-2-1 curve, c ≤ 0.04045 ? c/12.92 : ((c + 0.055)/1.055)^2.4; data textures
//! (normal and height maps) are taken as linear. Alpha is always linear.
//!
//! Level k + 1 averages 2×2 texels of level k (a box filter; an odd last row or column
//! is folded into its neighbour), down to 1×1. Texel (i, j) of a W×H level covers
//! [i/W, (i+1)/W) × [j/H, (j+1)/H) in (u, v); v grows downwards (row 0 at the top).

use std::collections::TryReserveError;

use glam::{Vec2, Vec4};
use rayon::prelude::*;

use crate::shading::texture::Wrap;

/// One level of a pyramid: `width`×`height` texels, row-major from the top.
#[derive(Clone, Debug, PartialEq)]
struct Level {
    width: u32,
    height: u32,
    texels: Vec<Vec4>,
}

/// A mip-mapped image of linear RGBA texels.
#[derive(Clone, Debug, PartialEq)]
pub struct MipMap {
    levels: Vec<Level>,
}

/// sRGB-encoded value in [0, 1] to linear.
#[inline]
#[must_use]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.040_45 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// How a sample is filtered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    /// Wrap mode in u and v.
    pub wrap: [Wrap; 2],
    /// Nearest texel when magnified (else bilinear).
    pub nearest: bool,
}

fn wrap_index(i: i64, n: u32, wrap: Wrap) -> usize {
    let n = i64::from(n);
    let k = match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n { m } else { 2 * n - 1 - m }
        }
    };
    k as usize
}

impl Level {
    #[inline]
    fn texel(&self, x: i64, y: i64, wrap: [Wrap; 2]) -> Vec4 {
        let (i, j) = (wrap_index(x, self.width, wrap[0]), wrap_index(y, self.height, wrap[1]));
        self.texels[j * self.width as usize + i]
    }

    fn nearest(&self, uv: Vec2, wrap: [Wrap; 2]) -> Vec4 {
        let x = (uv.x * self.width as f32).floor();
        let y = (uv.y * self.height as f32).floor();
        self.texel(x as i64, y as i64, wrap)
    }

    fn bilinear(&self, uv: Vec2, wrap: [Wrap; 2]) -> Vec4 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let a = self.texel(x0, y0, wrap).lerp(self.texel(x0 + 1, y0, wrap), fx);
        let b = self.texel(x0, y0 + 1, wrap).lerp(self.texel(x0 + 1, y0 + 1, wrap), fx);
        a.lerp(b, fy)
    }

    /// The next level: each texel the mean of 2×2 (at odd edges 2×3, 3×2 or 3×3)
    /// texels of this one, written in place into one allocation (which may fail).
    fn half(&self) -> Result<Level, TryReserveError> {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let (sw, sh) = (self.width as usize, self.height as usize);
        let src = |x: usize, y: usize| self.texels[y.min(sh - 1) * sw + x.min(sw - 1)];
        let (wu, hu) = (w as usize, h as usize);
        let mut texels = Vec::new();
        texels.try_reserve_exact(wu * hu)?;
        texels.resize(wu * hu, Vec4::ZERO);
        texels.par_chunks_mut(wu).enumerate().for_each(|(y, row)| {
            // Odd sizes: the last output texel also takes the leftover row/column.
            let ys: &[usize] = if y == hu - 1 && sh > 1 && sh % 2 == 1 { &[0, 1, 2] } else { &[0, 1] };
            for (x, out) in row.iter_mut().enumerate() {
                let xs: &[usize] = if x == wu - 1 && sw > 1 && sw % 2 == 1 { &[0, 1, 2] } else { &[0, 1] };
                let mut sum = Vec4::ZERO;
                for &dy in ys {
                    for &dx in xs {
                        sum += src(2 * x + dx, 2 * y + dy);
                    }
                }
                *out = sum / (xs.len() * ys.len()) as f32;
            }
        });
        Ok(Level { width: w, height: h, texels })
    }
}

impl MipMap {
    /// A pyramid over `width`×`height` linear texels (row-major from the top).
    ///
    /// # Panics
    /// When `texels.len() != width·height` or the image is empty (callers check), or
    /// when memory runs out ([`Self::try_new`] returns that as an error instead).
    #[must_use]
    pub fn new(width: u32, height: u32, texels: Vec<Vec4>) -> Self {
        Self::try_new(width, height, texels).unwrap_or_else(|e| panic!("mip pyramid of {width}×{height}: {e}"))
    }

    /// As [`Self::new`], with an error when a level cannot be allocated.
    ///
    /// # Errors
    /// The allocation's.
    ///
    /// # Panics
    /// When `texels.len() != width·height` or the image is empty (callers check).
    pub fn try_new(width: u32, height: u32, texels: Vec<Vec4>) -> Result<Self, TryReserveError> {
        assert!(width > 0 && height > 0 && texels.len() == width as usize * height as usize);
        let mut levels = vec![Level { width, height, texels }];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let next = last.half()?;
            levels.push(next);
        }
        Ok(MipMap { levels })
    }

    /// Size of level 0.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// Size of `level`, if there is one.
    #[must_use]
    pub fn level_size(&self, level: usize) -> Option<(u32, u32)> {
        self.levels.get(level).map(|l| (l.width, l.height))
    }

    /// Number of levels (1 for a 1×1 image).
    #[must_use]
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The texel value at (`x`, `y`) of `level` (no wrapping; for tests and tools).
    #[must_use]
    pub fn texel(&self, level: usize, x: u32, y: u32) -> Option<Vec4> {
        let l = self.levels.get(level)?;
        (x < l.width && y < l.height).then(|| l.texels[y as usize * l.width as usize + x as usize])
    }

    /// The filtered value at `uv` for a footprint `width` wide in UV units (0: a point).
    /// Level of detail λ = log₂(width·max(W, H)): λ ≤ 0 magnifies (level 0, nearest or
    /// bilinear), else levels ⌊λ⌋ and ⌊λ⌋ + 1 are blended (trilinear).
    #[must_use]
    pub fn sample(&self, uv: Vec2, width: f32, sampler: Sampler) -> Vec4 {
        let (w, h) = self.size();
        let lod = (width * w.max(h) as f32).log2();
        if lod.is_nan() || lod <= 0.0 {
            let base = &self.levels[0];
            return if sampler.nearest { base.nearest(uv, sampler.wrap) } else { base.bilinear(uv, sampler.wrap) };
        }
        let last = self.levels.len() - 1;
        let k = (lod.floor() as usize).min(last);
        let f = if k == last { 0.0 } else { lod - k as f32 };
        let a = self.levels[k].bilinear(uv, sampler.wrap);
        if f == 0.0 {
            return a;
        }
        a.lerp(self.levels[k + 1].bilinear(uv, sampler.wrap), f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REPEAT: Sampler = Sampler { wrap: [Wrap::Repeat; 2], nearest: false };

    fn ramp(width: u32) -> MipMap {
        MipMap::new(width, 1, (0..width).map(|i| Vec4::splat(i as f32)).collect())
    }

    #[test]
    fn srgb_decoding_follows_the_standard_curve() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert_eq!(srgb_to_linear(1.0), 1.0);
        assert!((srgb_to_linear(0.04045) - 0.003_130_8).abs() < 1e-7, "both branches meet");
        // 8-bit 188 → 0.5029 (the classic "sRGB 188 is linear one half").
        assert!((srgb_to_linear(188.0 / 255.0) - 0.502_886_5).abs() < 1e-6);
        assert!((srgb_to_linear(128.0 / 255.0) - 0.215_860_5).abs() < 1e-6);
    }

    #[test]
    fn wrap_modes() {
        let m = ramp(4);
        let at = |u: f32, wrap: Wrap| m.sample(Vec2::new(u, 0.5), 0.0, Sampler { wrap: [wrap; 2], nearest: true }).x;
        // Texel centres 0.125, 0.375, ...: u = 1.125 is texel 0 again (repeat), the
        // last texel (clamp), the last texel mirrored (mirrored repeat).
        assert_eq!(at(1.125, Wrap::Repeat), 0.0);
        assert_eq!(at(1.125, Wrap::ClampToEdge), 3.0);
        assert_eq!(at(1.125, Wrap::MirroredRepeat), 3.0);
        assert_eq!(at(1.375, Wrap::MirroredRepeat), 2.0);
        assert_eq!(at(-0.125, Wrap::Repeat), 3.0);
        assert_eq!(at(-0.125, Wrap::ClampToEdge), 0.0);
        assert_eq!(at(-0.125, Wrap::MirroredRepeat), 0.0);
        assert_eq!(at(-0.375, Wrap::MirroredRepeat), 1.0);
        assert_eq!(at(2.125, Wrap::MirroredRepeat), 0.0);
        // Bilinear across the seam: halfway between texel 3 and texel 0 (repeat) or 3 (clamp).
        let bl = |wrap: Wrap| m.sample(Vec2::new(1.0, 0.5), 0.0, Sampler { wrap: [wrap; 2], nearest: false }).x;
        assert_eq!(bl(Wrap::Repeat), 1.5);
        assert_eq!(bl(Wrap::ClampToEdge), 3.0);
        assert_eq!(bl(Wrap::MirroredRepeat), 3.0);
    }

    #[test]
    fn bilinear_interpolates_between_texel_centres() {
        let m = ramp(4);
        assert_eq!(m.sample(Vec2::new(0.25, 0.5), 0.0, REPEAT).x, 0.5);
        assert_eq!(m.sample(Vec2::new(0.375, 0.5), 0.0, REPEAT).x, 1.0);
        assert_eq!(m.sample(Vec2::new(0.5, 0.5), 0.0, REPEAT).x, 1.5);
    }

    #[test]
    fn pyramid_averages_down_to_one_texel() {
        let m = ramp(8);
        assert_eq!(m.levels(), 4);
        assert_eq!(m.texel(1, 0, 0), Some(Vec4::splat(0.5)));
        assert_eq!(m.texel(3, 0, 0), Some(Vec4::splat(3.5)));
        // Odd sizes keep every texel: 3 → 1 averages all three.
        assert_eq!(ramp(3).texel(1, 0, 0), Some(Vec4::splat(1.0)));
        // A footprint as wide as the image reads the 1×1 average; half way between
        // levels blends them.
        assert_eq!(m.sample(Vec2::new(0.3, 0.5), 1.0, REPEAT).x, 3.5);
        let checker = MipMap::new(2, 2, vec![Vec4::ONE, Vec4::ZERO, Vec4::ZERO, Vec4::ONE]);
        assert_eq!(checker.sample(Vec2::new(0.25, 0.25), 1.0, REPEAT), Vec4::splat(0.5));
        assert_eq!(checker.sample(Vec2::new(0.25, 0.25), 0.0, REPEAT), Vec4::ONE);
    }
}
