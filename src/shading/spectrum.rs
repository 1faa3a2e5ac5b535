//! Sampled spectra for spectral transport: N wavelengths per camera sample, each
//! carrying radiance, after A. Wilkie, S. Nawaz, M. Droske, A. Weidlich, J. Hanika,
//! "Hero Wavelength Spectral Sampling", EGSR 2014.
//!
//! * Sampling: the hero λ₀ = 360 + 470·u nm (u uniform in [0, 1), stratified over the
//!   pixel's samples by the caller) and the others rotated from it,
//!   λᵢ = 360 + 470·frac(u + i/N), so the N wavelengths are stratified over 360–830 nm
//!   and each is uniformly distributed (pdf p(λ) = 1/470 nm⁻¹).
//! * Estimate of a pixel sample's colour: XYZ = (470/N)·Σᵢ (x̄, ȳ, z̄)(λᵢ)·L(λᵢ).
//! * Inputs: reflectances upsampled with Smits ([`super::rgb_to_spectrum`]); light
//!   colours and emission as Smits(rgb)(λ)·k·D65(λ), k so that a white light has Y = 1
//!   ([`super::cie::D65_SCALE`]); a blackbody light's as Smits(rgb)(λ)·B̂(λ), with B̂
//!   its Planck spectrum normalised the same way ([`super::cie::Blackbody`]).
//! * Dispersion: where a dispersive interface refracts, the path keeps only the hero
//!   wavelength, weighted ×N (pbrt-v4's `SampledWavelengths::TerminateSecondary`): an
//!   unbiased estimate, since λ₀ is uniform over the whole range.

use glam::{Vec3, Vec4};

use super::cie::{Blackbody, D65_SCALE, LAMBDA_MAX, LAMBDA_MIN, cmf, d65, within_1nm_grid, xyz_to_linear_srgb};
use super::rgb_to_spectrum::{basis_at, weights};
use crate::color::Rgb;

/// Most wavelengths per camera sample.
pub const MAX_WAVELENGTHS: usize = 64;

/// Entries of the table: 360 to 830 nm inclusive, every 1 nm.
const TABLE_LEN: usize = 471;
/// Per entry: k·D65, x̄, ȳ, z̄, Smits' seven basis spectra, and one slot of padding.
const TABLE_WIDTH: usize = 12;

/// The functions behind one table entry, evaluated exactly at `lambda` nm.
fn table_entry(lambda: f32) -> [f32; TABLE_WIDTH] {
    let c = cmf(lambda);
    let b = basis_at(lambda);
    [*D65_SCALE * d65(lambda), c.x, c.y, c.z, b[0], b[1], b[2], b[3], b[4], b[5], b[6], 0.0]
}

/// Everything a wavelength needs, every 1 nm: k·D65, the colour matching functions and
/// Smits' basis, interleaved so that one wavelength reads two neighbouring entries, and
/// linearly interpolated by [`Wavelengths::resample`]. D65 and the CMFs are themselves
/// linear between samples on this grid (the CMF table is at 1 nm, D65 at 10 nm), so
/// the interpolation reproduces them to rounding. Smits' basis is linear between
/// knots 37.8 nm apart that do not fall on the grid: in the 1 nm cells that hold a
/// knot the table's chord departs from it by at most 4.8·10⁻³ (a reflectance of 1 is
/// 1), and nowhere else. That is the price of one lookup for all eleven functions
/// instead of evaluating the basis per wavelength, which took 5% of a spectral
/// render's instructions.
///
/// Entries are three 4-lane vectors, so that interpolating one is three vector
/// operations.
static TABLE: std::sync::LazyLock<Box<[[Vec4; 3]; TABLE_LEN]>> = std::sync::LazyLock::new(|| {
    Box::new(std::array::from_fn(|j| {
        let e = table_entry(LAMBDA_MIN + j as f32);
        std::array::from_fn(|q| Vec4::from_slice(&e[4 * q..4 * q + 4]))
    }))
});

/// The capacity of spectra for `n` wavelengths: the smallest of 4, 8, 16, 32 and
/// [`MAX_WAVELENGTHS`] that holds them. Transport is compiled once per capacity, so
/// that a sample's spectra are no larger than its N needs: with one 64-slot size for
/// all, copying spectra (throughputs, the branch stack) took a quarter of the
/// instructions at N = 4.
#[must_use]
pub fn capacity(n: usize) -> usize {
    match n {
        0..=4 => 4,
        5..=8 => 8,
        9..=16 => 16,
        17..=32 => 32,
        _ => MAX_WAVELENGTHS,
    }
}

/// Radiance or a weight at the N wavelengths of a [`Wavelengths`], in `C` ≥ N slots.
/// Slots past N carry no meaning: arithmetic runs over all `C` (fixed-length loops
/// the compiler vectorises) and everything that reads a spectrum reads the first N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spectrum<const C: usize> {
    v: [f32; C],
    n: u8,
}

impl<const C: usize> Spectrum<C> {
    /// Zero at `n` wavelengths (at most `C`).
    #[inline]
    #[must_use]
    pub fn zero(n: usize) -> Self {
        Spectrum { v: [0.0; C], n: n.min(C) as u8 }
    }

    /// `x` at every one of `n` wavelengths.
    #[inline]
    #[must_use]
    pub fn splat(n: usize, x: f32) -> Self {
        let mut s = Self::zero(n);
        s.values_mut().fill(x);
        s
    }

    /// Number of wavelengths.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        usize::from(self.n)
    }

    /// True for a spectrum of no wavelengths.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The values.
    #[inline]
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.v[..self.len()]
    }

    /// The values, mutable.
    #[inline]
    pub fn values_mut(&mut self) -> &mut [f32] {
        let n = self.len();
        &mut self.v[..n]
    }

    /// The spectrum at `n` wavelengths (at most `C`) with the values `v` (slots past `n`
    /// mean nothing).
    #[inline]
    #[must_use]
    pub fn from_slots(n: usize, v: [f32; C]) -> Self {
        Spectrum { v, n: n.min(C) as u8 }
    }

    /// Largest value (NaN if any is NaN).
    #[inline]
    #[must_use]
    pub fn max_value(&self) -> f32 {
        // Branch-free: the NaN test and the comparison per value, the NaN decided once.
        let (mut m, mut nan) = (f32::NEG_INFINITY, false);
        for &x in self.values() {
            nan |= x.is_nan();
            m = if x > m { x } else { m };
        }
        if nan { f32::NAN } else { m }
    }

    /// True when every value is 0.
    #[inline]
    #[must_use]
    pub fn is_black(&self) -> bool {
        self.values().iter().all(|&x| x == 0.0)
    }

    /// Multiplies every value by `k`.
    #[inline]
    #[must_use]
    pub fn scaled(mut self, k: f32) -> Self {
        self.v.iter_mut().for_each(|x| *x *= k);
        self
    }

    /// Keeps the hero (index 0) alone, times N: pbrt's `TerminateSecondary`.
    #[inline]
    #[must_use]
    pub fn hero_only(mut self) -> Self {
        let n = self.len() as f32;
        let v = self.values_mut();
        if let Some((hero, rest)) = v.split_first_mut() {
            *hero *= n;
            rest.fill(0.0);
        }
        self
    }
}

impl<const C: usize> std::ops::Mul for Spectrum<C> {
    type Output = Spectrum<C>;
    #[inline]
    fn mul(mut self, o: Spectrum<C>) -> Spectrum<C> {
        self.v.iter_mut().zip(&o.v).for_each(|(a, b)| *a *= b);
        self
    }
}

impl<const C: usize> std::ops::MulAssign for Spectrum<C> {
    #[inline]
    fn mul_assign(&mut self, o: Spectrum<C>) {
        *self = *self * o;
    }
}

impl<const C: usize> std::ops::AddAssign for Spectrum<C> {
    #[inline]
    fn add_assign(&mut self, o: Spectrum<C>) {
        self.v.iter_mut().zip(&o.v).for_each(|(a, b)| *a += b);
    }
}

/// The wavelengths of one camera sample, with what shading needs at each precomputed:
/// Smits' basis, the normalised D65 and the colour matching functions.
/// `C` is the capacity ([`capacity`]) of the spectra it gives.
#[derive(Clone, Debug)]
pub struct Wavelengths<const C: usize> {
    n: usize,
    /// [`Self::hero_weight`]: the sample's N, except in a set of one wavelength split
    /// off on its own ([`Self::single`]), where it is 1.
    sampled: usize,
    lambda: [f32; C],
    /// Smits' seven basis spectra, each over the wavelengths (so that upsampling a
    /// colour is three multiply-adds over whole arrays).
    basis: [[f32; C]; 7],
    illuminant: [f32; C],
    cmf: [Vec3; C],
    /// Where each wavelength falls on the 1 nm grid (see [`within_1nm_grid`]), for
    /// the blackbody tables of the lights.
    cell: [u16; C],
    frac: [f32; C],
}

impl<const C: usize> Wavelengths<C> {
    /// `n` (1 to `C`) wavelengths from `u` in [0, 1): hero
    /// λ₀ = 360 + 470·u, λᵢ = 360 + 470·frac(u + i/n).
    #[must_use]
    pub fn sample(n: usize, u: f32) -> Self {
        let mut w = Wavelengths {
            n: 0,
            sampled: 0,
            lambda: [0.0; C],
            basis: [[0.0; C]; 7],
            illuminant: [0.0; C],
            cmf: [Vec3::ZERO; C],
            cell: [0; C],
            frac: [0.0; C],
        };
        w.resample(n, u);
        w
    }

    /// [`Self::sample`] in place (the set is a few kilobytes: the renderer keeps one per
    /// thread and refills it for every camera sample).
    pub fn resample(&mut self, n: usize, u: f32) {
        let n = n.clamp(1, C);
        let w = self;
        (w.n, w.sampled) = (n, n);
        let table: &[[Vec4; 3]; TABLE_LEN] = &TABLE;
        for i in 0..n {
            // frac(u + i/n): the sum is below 2. (`f32::fract` is a library call on
            // x86-64 without SSE4.1.)
            let x = u + i as f32 / n as f32;
            let f = if x >= 1.0 { x - 1.0 } else { x };
            let l = LAMBDA_MIN + (LAMBDA_MAX - LAMBDA_MIN) * f;
            w.lambda[i] = l;
            // l is in [360, 830] nm, so on the grid.
            let (j, t) = within_1nm_grid(l);
            (w.cell[i], w.frac[i]) = (j as u16, t);
            let (a, b) = (&table[j], &table[j + 1]);
            let lerp = |q: usize| a[q] + (b[q] - a[q]) * t;
            let (d, s, r) = (lerp(0), lerp(1), lerp(2));
            w.illuminant[i] = d.x;
            w.cmf[i] = Vec3::new(d.y, d.z, d.w);
            for (basis, b) in w.basis.iter_mut().zip([s.x, s.y, s.z, s.w, r.x, r.y, r.z]) {
                basis[i] = b;
            }
        }
    }

    /// [`Self::sample`] evaluating every function exactly at each wavelength instead of
    /// interpolating the table (for tests of the table).
    #[cfg(test)]
    #[must_use]
    fn sample_exact(n: usize, u: f32) -> Self {
        let mut w = Self::sample(n, u);
        for i in 0..w.n {
            let e = table_entry(w.lambda[i]);
            w.illuminant[i] = e[0];
            w.cmf[i] = Vec3::new(e[1], e[2], e[3]);
            for (basis, &b) in w.basis.iter_mut().zip(&e[4..11]) {
                basis[i] = b;
            }
        }
        w
    }

    /// N.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.n
    }

    /// What the throughput of a branch that carries one wavelength of this set stands
    /// for, for the throughput cutoff: N for the sample's own set and the hero's
    /// ([`Self::hero`]), whose single wavelength is weighted ×N
    /// ([`Spectrum::hero_only`]); 1 for a wavelength split off on its own
    /// ([`Self::single`]), which carries its own share.
    #[inline]
    #[must_use]
    pub fn hero_weight(&self) -> usize {
        self.sampled
    }

    /// The hero wavelength alone, as a set of one with everything precomputed as here,
    /// for shading the branches that only the hero follows. Their radiance belongs in
    /// slot 0 of the sample's own spectrum, which this set's [`Self::to_xyz`] (at 1
    /// wavelength, not N) does not convert.
    #[must_use]
    pub fn hero(&self) -> Wavelengths<1> {
        self.single(0).weighted(self.sampled)
    }

    /// Wavelength `i` (below [`Self::len`]) alone, as [`Self::hero`] gives the hero, for
    /// the branches of a split dispersive refraction (one per wavelength); its radiance
    /// belongs in slot `i`.
    #[must_use]
    pub fn single(&self, i: usize) -> Wavelengths<1> {
        let i = i.min(self.n.saturating_sub(1));
        Wavelengths {
            n: 1,
            sampled: 1,
            lambda: [self.lambda[i]],
            basis: self.basis.map(|b| [b[i]]),
            illuminant: [self.illuminant[i]],
            cmf: [self.cmf[i]],
            cell: [self.cell[i]],
            frac: [self.frac[i]],
        }
    }

    /// This set with [`Self::hero_weight`] `w`.
    fn weighted(mut self, w: usize) -> Self {
        self.sampled = w;
        self
    }

    /// True for no wavelengths (never, for a sampled set).
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The wavelengths (nm); index 0 is the hero.
    #[inline]
    #[must_use]
    pub fn lambdas(&self) -> &[f32] {
        &self.lambda[..self.n]
    }

    /// The wavelengths (nm) in all `C` slots, for functions of λ evaluated side by side
    /// into a spectrum's slots; those past N are 0 and mean nothing.
    #[inline]
    #[must_use]
    pub fn lambda_slots(&self) -> &[f32; C] {
        &self.lambda
    }

    /// A reflectance `rgb` upsampled (Smits) at these wavelengths: Σₖ wₖ·basisₖ(λ) over
    /// the (at most three) basis spectra with non-zero weight, in basis order.
    #[inline]
    #[must_use]
    pub fn reflectance(&self, rgb: Rgb) -> Spectrum<C> {
        let mut s = Spectrum::zero(self.n);
        if rgb == Rgb::ONE {
            s.values_mut().fill(1.0);
            return s;
        }
        for (&w, basis) in weights(rgb.to_array()).iter().zip(&self.basis) {
            if w != 0.0 {
                s.v.iter_mut().zip(basis).for_each(|(x, b)| *x += w * b);
            }
        }
        s
    }

    /// A light colour or emitted radiance `rgb`: Smits(rgb)(λ)·k·D65(λ).
    #[inline]
    #[must_use]
    pub fn illuminant(&self, rgb: Rgb) -> Spectrum<C> {
        let mut s = self.reflectance(rgb);
        s.values_mut().iter_mut().zip(&self.illuminant).for_each(|(x, d)| *x *= d);
        s
    }

    /// A light's colour `rgb` with the spectral shape of `blackbody`, or of D65 when
    /// there is none: Smits(rgb)(λ)·B̂(λ) (see [`Self::illuminant`]).
    #[inline]
    #[must_use]
    pub fn light(&self, rgb: Rgb, blackbody: Option<&Blackbody>) -> Spectrum<C> {
        let Some(b) = blackbody else { return self.illuminant(rgb) };
        let mut s = self.reflectance(rgb);
        for ((x, &i), &t) in s.values_mut().iter_mut().zip(&self.cell).zip(&self.frac) {
            *x *= b.on_grid(usize::from(i), t);
        }
        s
    }

    /// XYZ = (470/N)·Σᵢ cmf(λᵢ)·L(λᵢ).
    #[must_use]
    pub fn to_xyz(&self, l: &Spectrum<C>) -> Vec3 {
        let sum: Vec3 = l.values().iter().zip(&self.cmf).map(|(&x, c)| *c * x).sum();
        sum * ((LAMBDA_MAX - LAMBDA_MIN) / self.n as f32)
    }

    /// The sample's white-balanced linear sRGB, unclamped (see [`super::cie`]).
    #[must_use]
    pub fn to_rgb(&self, l: &Spectrum<C>) -> Rgb {
        xyz_to_linear_srgb(self.to_xyz(l))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wavelengths_are_stratified_around_the_hero() {
        let w = Wavelengths::<4>::sample(4, 0.1);
        let l = w.lambdas();
        assert!((l[0] - (360.0 + 47.0)).abs() < 1e-3);
        assert!((l[1] - (360.0 + 470.0 * 0.35)).abs() < 1e-3);
        assert!((l[3] - (360.0 + 470.0 * 0.85)).abs() < 1e-3);
        let w = Wavelengths::<4>::sample(4, 0.9);
        assert!((w.lambdas()[1] - (360.0 + 470.0 * 0.15)).abs() < 1e-2, "wraps around");
    }

    #[test]
    fn white_light_averages_to_white() {
        // Over u, the mean of the white illuminant's RGB is (1, 1, 1).
        for n in [1, 4, 16] {
            let m = 64;
            let mut sum = Rgb::ZERO;
            for k in 0..m {
                let w = Wavelengths::<16>::sample(n, (k as f32 + 0.5) / m as f32);
                sum += w.to_rgb(&w.illuminant(Rgb::ONE));
            }
            let mean = sum / m as f32;
            assert!((mean - Rgb::ONE).abs().max_element() < 0.01, "N = {n}: {mean}");
        }
    }

    #[test]
    fn the_table_matches_the_functions() {
        // Smits' basis departs from the table's chords only in the cells that hold one of
        // its knots (see `TABLE`), by at most 4.8·10⁻³.
        for k in 0..997 {
            let u = (k as f32 + 0.37) / 997.0;
            let (fast, exact) = (Wavelengths::<4>::sample(4, u), Wavelengths::<4>::sample_exact(4, u));
            for i in 0..4 {
                let rel = |a: f32, b: f32| (a - b).abs() / b.abs();
                assert!(rel(fast.illuminant[i], exact.illuminant[i]) < 1e-5, "D65 at {}", fast.lambda[i]);
                for c in 0..3 {
                    // Absolute: the peaks of x̄, ȳ, z̄ are 1.06, 1.0 and 1.78.
                    assert!((fast.cmf[i][c] - exact.cmf[i][c]).abs() < 1e-6, "cmf {c} at {}", fast.lambda[i]);
                }
                for (k, (f, e)) in fast.basis.iter().zip(&exact.basis).enumerate() {
                    let err = (f[i] - e[i]).abs();
                    assert!(err < 4.8e-3, "basis {k} at {}: {err}", fast.lambda[i]);
                }
            }
        }
    }

    #[test]
    fn hero_only_keeps_the_estimate_unbiased() {
        let s = Spectrum::<4>::splat(4, 2.0).hero_only();
        assert_eq!(s.values(), &[8.0, 0.0, 0.0, 0.0]);
        assert_eq!(s.max_value(), 8.0);
        let mut t = Spectrum::<4>::splat(2, 1.0);
        t += Spectrum::<4>::splat(2, 0.5);
        assert_eq!((t * Spectrum::<4>::splat(2, 2.0)).values(), &[3.0, 3.0]);
    }

    #[test]
    fn the_heros_own_set_is_slot_0_of_the_sample() {
        // Hero-only branches are shaded with `hero()`: every function of λ it gives must
        // be the full set's slot 0, bit for bit, and the cutoff's N the sample's.
        let warm = Blackbody::new(3200.0);
        for k in 0..200 {
            let u = (k as f32 + 0.5) / 200.0;
            let w = Wavelengths::<16>::sample(13, u);
            let h = w.hero();
            assert_eq!((h.len(), h.hero_weight(), w.hero_weight()), (1, 13, 13));
            let last = w.single(12);
            assert_eq!((last.len(), last.hero_weight(), last.lambdas()[0]), (1, 1, w.lambdas()[12]));
            assert_eq!(h.lambdas()[0].to_bits(), w.lambdas()[0].to_bits());
            for rgb in [Rgb::ONE, Rgb::new(0.8, 0.3, 0.1), Rgb::new(0.1, 0.5, 0.9), Rgb::splat(0.04)] {
                let pairs = [
                    (w.reflectance(rgb).values()[0], h.reflectance(rgb).values()[0]),
                    (w.illuminant(rgb).values()[0], h.illuminant(rgb).values()[0]),
                    (w.light(rgb, Some(&warm)).values()[0], h.light(rgb, Some(&warm)).values()[0]),
                ];
                for (full, hero) in pairs {
                    assert_eq!(full.to_bits(), hero.to_bits(), "u = {u}, {rgb:?}");
                }
            }
        }
    }
}
