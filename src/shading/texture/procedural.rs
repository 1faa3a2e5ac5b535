//! Procedural patterns on Perlin's improved noise ([`super::perlin`]): the value
//! f(p) ∈ [0, 1] of a [`Pattern`] at a point p (already multiplied by the frequency).
//!
//! * checker: (⌊x⌋ + ⌊y⌋ + ⌊z⌋) mod 2 (UV-space textures pass z = 0);
//! * noise: ½ + ½·noise(p); fBm: ½ + ½·fbm(p); turbulence: turbulence(p);
//! * marble: ½ + ½·sin(x + strength·turbulence(p)) (Perlin 1985: veins across x);
//! * wood: fract(√(x² + z²) + strength·noise(p)), rings about the y axis.

use glam::Vec3;

use super::perlin::{fbm, noise, turbulence};
use crate::color::Rgb;
use crate::shading::texture::{Pattern, Procedural};

impl Pattern {
    /// f(p) ∈ [0, 1].
    #[must_use]
    pub fn value(&self, p: Vec3) -> f32 {
        let f = match *self {
            Pattern::Checker => {
                let s = p.x.floor() + p.y.floor() + p.z.floor();
                if s.rem_euclid(2.0) >= 1.0 { 1.0 } else { 0.0 }
            }
            Pattern::Noise => 0.5 + 0.5 * noise(p),
            Pattern::Fbm { octaves } => 0.5 + 0.5 * fbm(p, octaves),
            Pattern::Turbulence { octaves } => turbulence(p, octaves),
            Pattern::Marble { octaves, strength } => 0.5 + 0.5 * (p.x + strength * turbulence(p, octaves)).sin(),
            Pattern::Wood { strength } => {
                let r = (p.x * p.x + p.z * p.z).sqrt() + strength * noise(p);
                r - r.floor()
            }
        };
        f.clamp(0.0, 1.0)
    }
}

impl Procedural {
    /// f at the texture-space point `p` (frequency applied here).
    #[must_use]
    pub fn value(&self, p: Vec3) -> f32 {
        self.pattern.value(p * self.frequency)
    }

    /// The colour at `p`: (1 − f)·`colors[0]` + f·`colors[1]`.
    #[must_use]
    pub fn color(&self, p: Vec3) -> Rgb {
        self.colors[0].lerp(self.colors[1], self.value(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::texture::TexSpace;

    #[test]
    fn checker_alternates_in_unit_cells() {
        let c = Pattern::Checker;
        assert_eq!(c.value(Vec3::new(0.5, 0.5, 0.0)), 0.0);
        assert_eq!(c.value(Vec3::new(1.5, 0.5, 0.0)), 1.0);
        assert_eq!(c.value(Vec3::new(-0.5, 0.5, 0.0)), 1.0);
        assert_eq!(c.value(Vec3::new(1.5, 1.5, 0.5)), 0.0);
        assert_eq!(c.value(Vec3::new(1.5, 1.5, 1.5)), 1.0);
    }

    #[test]
    fn patterns_stay_in_range_and_mix_their_colours() {
        let patterns = [
            Pattern::Noise,
            Pattern::Fbm { octaves: 5 },
            Pattern::Turbulence { octaves: 5 },
            Pattern::Marble { octaves: 5, strength: 4.0 },
            Pattern::Wood { strength: 2.0 },
        ];
        for pattern in patterns {
            let t = Procedural { pattern, colors: [Rgb::ZERO, Rgb::ONE], space: TexSpace::Object, frequency: 3.0 };
            for i in 0..500 {
                let p = Vec3::new(i as f32 * 0.0371, (i % 13) as f32 * 0.11, -(i as f32) * 0.013);
                let f = t.value(p);
                assert!((0.0..=1.0).contains(&f), "{pattern:?} {p} {f}");
                assert_eq!(t.color(p), Rgb::splat(f));
            }
        }
        // Noise is ½ on the lattice; wood is the distance to the axis there.
        assert_eq!(Pattern::Noise.value(Vec3::new(1.0, 2.0, 3.0)), 0.5);
        assert_eq!(Pattern::Wood { strength: 1.0 }.value(Vec3::new(3.0, 1.0, 4.0)), 0.0);
        assert!((Pattern::Wood { strength: 0.0 }.value(Vec3::new(0.0, 1.0, 2.25)) - 0.25).abs() < 1e-6);
        // Marble with no turbulence is ½ + ½·sin x.
        let m = Pattern::Marble { octaves: 3, strength: 0.0 };
        assert!((m.value(Vec3::new(std::f32::consts::FRAC_PI_2, 0.3, 0.7)) - 1.0).abs() < 1e-6);
    }
}
