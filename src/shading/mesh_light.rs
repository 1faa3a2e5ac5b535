//! Emissive meshes as lights: every triangle whose material emits and lights the scene
//! ([`super::material::Material::light`]), gathered into one light and sampled by area.
//!
//! A point p receives from an emitting triangle of radiance Lₑ(x) the irradiance
//! E = ∫ Lₑ(x) cosθ cosθₓ / |x − p|² dA. Direct lighting draws N points x on the
//! light: a triangle by an alias table over the triangles' estimated power (A. J. Walker,
//! 1977; M. D. Vose's construction, 1991), so that a bright panel gets the samples and a
//! dark rim few, then a direction toward it:
//!
//! * uniform over the triangle's solid angle Ω ([`SphericalTriangle`], Arvo 1995) where
//!   it is near (area over squared distance above [`NEAR`]) and Ω is in
//!   [`SOLID_ANGLE_RANGE`]: a large triangle near the point (a lamp's panel
//!   over a desk) gets no more samples at its far corner than it lights there;
//!   1/pdf(ω) = Ω / P(triangle);
//! * elsewhere (far, small or edge-on triangles, where area and solid angle differ
//!   little), uniform over its area by the low-distortion map of E. Heitz ("A
//!   Low-Distortion Map Between Triangle and Square", 2019); 1/pdf(ω) =
//!   A·|cosθₓ| / (d²·P(triangle)).
//!
//! Both maps keep the N stratified samples ([`super::area_light::stratified`]) spread
//! over the triangle.
//!
//! The N samples of one shading point go through one [`SeenFrom`], which sets up each
//! triangle they draw once (its vertices and normal, and near it the spherical
//! triangle and its plane), not once per sample.
//!
//! The power a triangle is chosen by is its area times the luminance of its mean
//! emission (the caller estimates it, from the emission texture's mip level covering
//! the triangle), floored at [`POWER_FLOOR`] of its untextured emission, so that a
//! triangle whose estimate is black but whose texture has a lit texel is still drawn:
//! the estimate is unbiased whatever the power estimate says, and only its noise depends
//! on it.
//!
//! Emission is two-sided, as camera rays see it: a triangle lights both its faces. The
//! point a shadow ray aims at is pushed off the triangle toward the shading point by the
//! robust offset ([`robust_origin`]), so that the emitter does not shadow itself.

use std::sync::Arc;

use glam::{Affine3A, DVec3, Vec3};

use super::spherical_triangle::{SOLID_ANGLE_RANGE, SphericalTriangle};
use crate::color::Rgb;
use crate::geom::TriangleMesh;
use crate::geom::offset::{face_toward, robust_origin, triangle_point_error};

/// A textured triangle's sampling power never falls below this fraction of what its
/// untextured emission would give (see the module's text).
pub const POWER_FLOOR: f32 = 1e-3;

/// A triangle of area A at distance d from the shading point is sampled by its solid
/// angle when A/d² exceeds this (and its solid angle is in [`SOLID_ANGLE_RANGE`]);
/// smaller, cos θₓ/d² varies by a few percent over it, and area sampling does as well
/// without the spherical triangle's trigonometry.
pub const NEAR: f32 = 1e-2;

/// Bytes the light keeps per emitting triangle: its reference, its alias-table bin
/// and its probability.
pub const BYTES_PER_TRIANGLE: u64 = 8 + 8 + 4;

/// One emitting mesh of the scene, as placed.
#[derive(Clone, Debug)]
pub struct Emitter {
    /// The mesh (in object space when `to_world` is set).
    pub mesh: Arc<TriangleMesh>,
    /// The instance's transform, for an instanced mesh.
    pub to_world: Option<Affine3A>,
    /// The geometry id hits on it carry.
    pub geom_id: u32,
    /// Its material.
    pub material: u32,
    /// The material's emission (W·sr⁻¹·m⁻²), before any texture.
    pub emission: Rgb,
    /// Whether a texture multiplies `emission`.
    pub textured: bool,
}

impl Emitter {
    /// Triangle `prim` in world space, if it is valid.
    #[inline]
    #[must_use]
    pub fn triangle(&self, prim: u32) -> Option<[Vec3; 3]> {
        if !self.mesh.is_valid_triangle(prim as usize) {
            return None;
        }
        self.placed(prim)
    }

    /// Triangle `prim` in world space, unchecked (`None` only for indices out of range).
    #[inline]
    fn placed(&self, prim: u32) -> Option<[Vec3; 3]> {
        let [a, b, c] = self.mesh.triangle(prim as usize)?;
        Some(match self.to_world {
            Some(m) => [m.transform_point3(a), m.transform_point3(b), m.transform_point3(c)],
            None => [a, b, c],
        })
    }
}

/// Walker's alias table over n weights: one uniform number picks a bin, and within
/// it either the bin or its alias, in O(1).
#[derive(Clone, Debug, Default)]
pub struct AliasTable {
    /// Per bin: the probability of keeping it (else its alias) and the alias.
    bins: Vec<(f32, u32)>,
    /// Per entry, its probability.
    pmf: Vec<f32>,
}

impl AliasTable {
    /// The table of `weights` (≥ 0, finite), or `None` when they sum to zero or are not
    /// finite.
    #[must_use]
    pub fn new(weights: &[f64]) -> Option<Self> {
        let total: f64 = weights.iter().sum();
        if weights.is_empty() || !total.is_finite() || total <= 0.0 || weights.iter().any(|w| *w < 0.0) {
            return None;
        }
        let n = weights.len();
        let p: Vec<f64> = weights.iter().map(|w| w / total).collect();
        let mut scaled: Vec<f64> = p.iter().map(|x| x * n as f64).collect();
        let mut bins = vec![(1.0f32, 0u32); n];
        let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            bins[s] = (scaled[s] as f32, l as u32);
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What is left holds 1 up to rounding: kept whole.
        for i in small.into_iter().chain(large) {
            bins[i] = (1.0, i as u32);
        }
        Some(AliasTable { bins, pmf: p.iter().map(|&x| x as f32).collect() })
    }

    /// Entries in the table.
    #[must_use]
    pub fn len(&self) -> usize {
        self.pmf.len()
    }

    /// True for an empty table.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.pmf.is_empty()
    }

    /// The entry `u` ∈ [0, 1) picks, and `u` remapped to [0, 1) within the choice.
    #[inline]
    #[must_use]
    pub fn sample(&self, u: f32) -> (usize, f32) {
        let n = self.bins.len();
        let x = f64::from(u) * n as f64;
        let i = (x as usize).min(n - 1);
        let below = 1.0 - f32::EPSILON / 2.0;
        // Below 1 in f32 too, so that a bin kept whole (q = 1) is never left for its alias.
        let frac = ((x - i as f64) as f32).clamp(0.0, below);
        let (q, alias) = self.bins[i];
        if frac < q { (i, (frac / q).min(below)) } else { (alias as usize, ((frac - q) / (1.0 - q)).min(below)) }
    }

    /// The probability of entry `i`.
    #[inline]
    #[must_use]
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf[i]
    }
}

/// The emissive meshes of a scene as one light.
#[derive(Clone, Debug)]
pub struct MeshLight {
    emitters: Vec<Emitter>,
    /// Per emitting triangle: its emitter and its index in the emitter's mesh.
    triangles: Vec<(u32, u32)>,
    table: AliasTable,
    /// Shadow rays per shading point.
    pub samples: u32,
    /// Estimated power emitted from each side, π·Σ A·luminance(mean Lₑ) (W, in
    /// luminance).
    pub power: f64,
}

/// A point drawn on a mesh light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshSample {
    /// Where the shadow ray aims: the point pushed off its triangle toward the
    /// shading point.
    pub target: Vec3,
    /// The point on the triangle.
    pub point: Vec3,
    /// Unit direction from the shading point to `point`.
    pub wi: Vec3,
    /// Distance from the shading point to `point`.
    pub distance: f32,
    /// 1/pdf(ωᵢ) (sr): E ≈ Lₑ(x)·cosθ·weight for one sample.
    pub weight: f32,
    /// The emitter.
    pub emitter: u32,
    /// The triangle within the emitter's mesh.
    pub prim: u32,
    /// Barycentrics of `point` (of vertices 0, 1, 2).
    pub bary: [f32; 3],
    /// Unit geometric normal of the triangle, (p₁ − p₀) × (p₂ − p₀) normalised.
    pub ng: Vec3,
}

/// Heitz's map of [0, 1)² onto barycentrics uniform over a triangle.
#[inline]
fn square_to_triangle(u: f32, v: f32) -> [f32; 3] {
    let (b0, b1) = if v > u {
        let b0 = 0.5 * u;
        (b0, v - b0)
    } else {
        let b1 = 0.5 * v;
        (u - b1, b1)
    };
    [b0, b1, (1.0 - b0 - b1).max(0.0)]
}

impl MeshLight {
    /// The light of `emitters`' valid triangles, each drawn with probability proportional
    /// to `power(emitter, triangle, its world-space vertices)` (≥ 0; triangles of zero
    /// power are left out), taking `samples` shadow rays per shading point. `None` when
    /// no triangle has power.
    #[must_use]
    pub fn new(
        emitters: Vec<Emitter>,
        samples: u32,
        mut power: impl FnMut(&Emitter, u32, [Vec3; 3]) -> f32,
    ) -> Option<Self> {
        let mut triangles = Vec::new();
        let mut weights = Vec::new();
        for (e, emitter) in emitters.iter().enumerate() {
            for prim in 0..emitter.mesh.len() as u32 {
                let Some(t) = emitter.triangle(prim) else { continue };
                let w = power(emitter, prim, t);
                if w > 0.0 && w.is_finite() {
                    triangles.push((e as u32, prim));
                    weights.push(f64::from(w));
                }
            }
        }
        let table = AliasTable::new(&weights)?;
        let power = std::f64::consts::PI * weights.iter().sum::<f64>();
        Some(MeshLight { emitters, triangles, table, samples: samples.max(1), power })
    }

    /// The emitters, indexed by [`MeshSample::emitter`].
    #[must_use]
    pub fn emitters(&self) -> &[Emitter] {
        &self.emitters
    }

    /// Emitting triangles the light samples.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Bytes the light keeps beside the meshes (which the scene owns).
    #[must_use]
    pub fn bytes(&self) -> u64 {
        self.triangles.len() as u64 * BYTES_PER_TRIANGLE
    }

    /// A point on the light for the shading point `p`, drawn by `u` ∈ [0, 1)²: `None`
    /// when it is at `p` or seen exactly edge-on. One sample of [`Self::seen_from`].
    #[must_use]
    pub fn sample(&self, p: Vec3, u: (f32, f32)) -> Option<MeshSample> {
        self.seen_from(p).sample(u)
    }

    /// The light as seen from the shading point `p`, for drawing its samples there.
    #[inline]
    #[must_use]
    pub fn seen_from(&self, p: Vec3) -> SeenFrom<'_> {
        SeenFrom { light: self, p, seen: [None; SEEN], next: 0 }
    }

    /// Triangle `k` as seen from `p`: `None` when it has no area.
    fn seen(&self, k: usize, p: Vec3) -> Option<Seen> {
        let (e, prim) = self.triangles[k];
        let emitter = &self.emitters[e as usize];
        // Valid: checked when the light was built.
        let [a, b, c] = emitter.placed(prim)?;
        let cross = (b - a).cross(c - a);
        let twice_area = cross.length();
        if twice_area.is_nan() || twice_area <= 0.0 {
            return None;
        }
        let ng = cross / twice_area;
        let pmf = self.table.pmf(k);
        // Ω ≤ A/d² about: a triangle under [`NEAR`] of that is drawn by area without
        // setting up its spherical triangle.
        let near = 0.5 * twice_area > NEAR * ((a + b + c) / 3.0 - p).length_squared();
        let spherical = near
            .then(|| SphericalTriangle::new(p, [a, b, c]))
            .flatten()
            .filter(|s| SOLID_ANGLE_RANGE.contains(&s.solid_angle()))
            // By solid angle, 1/pdf(ω) = Ω/P whatever the direction.
            .map(|s| (s, Plane::new(p, [a, b, c]), (s.solid_angle() / f64::from(pmf)) as f32));
        // The transform's rounding of the vertices: a few ulps of their magnitude.
        let placed_error = emitter.to_world.map(|_| 8.0 * f32::EPSILON * a.abs().max(b.abs()).max(c.abs()));
        Some(Seen { emitter: e, prim, t: [a, b, c], ng, twice_area, pmf, spherical, placed_error })
    }
}

/// Triangles a [`SeenFrom`] remembers: the few a shading point's samples mostly draw
/// (a lamp's two), each set up once.
const SEEN: usize = 4;

/// One emitting triangle as seen from a shading point: what its samples there share.
#[derive(Clone, Copy, Debug)]
struct Seen {
    emitter: u32,
    prim: u32,
    t: [Vec3; 3],
    ng: Vec3,
    twice_area: f32,
    pmf: f32,
    /// Drawn by solid angle: its spherical triangle, its plane, and 1/pdf(ω).
    spherical: Option<(SphericalTriangle, Plane, f32)>,
    /// For an instanced emitter, the transform's rounding of the vertices.
    placed_error: Option<Vec3>,
}

/// A [`MeshLight`] as seen from one shading point ([`MeshLight::seen_from`]): its
/// samples there share each triangle's setup (vertices, normal, spherical triangle and
/// plane, which cost most of a sample near a lamp), made on the first sample that
/// draws it, for the last 4 triangles drawn. The samples are those of
/// [`MeshLight::sample`], to the bit.
#[derive(Debug)]
pub struct SeenFrom<'a> {
    light: &'a MeshLight,
    p: Vec3,
    seen: [Option<(usize, Option<Seen>)>; SEEN],
    /// The slot the next new triangle takes.
    next: usize,
}

impl SeenFrom<'_> {
    /// A point on the light drawn by `u` ∈ [0, 1)²: `None` when it is at the shading
    /// point or seen exactly edge-on.
    #[must_use]
    pub fn sample(&mut self, u: (f32, f32)) -> Option<MeshSample> {
        let p = self.p;
        let (k, u0) = self.light.table.sample(u.0);
        let &Seen { emitter, prim, t: [a, b, c], ng, twice_area, pmf, ref spherical, placed_error } = self.seen(k)?;
        let (bary, by_solid_angle) = match spherical {
            Some((s, plane, weight)) => (plane.hit(s.sample((u0, u.1))?)?, Some(*weight)),
            None => (square_to_triangle(u0, u.1), None),
        };
        let point = bary[0] * a + bary[1] * b + bary[2] * c;
        let to = point - p;
        let d2 = to.length_squared();
        let distance = d2.sqrt();
        if !(distance > 0.0 && distance.is_finite()) {
            return None;
        }
        let wi = to / distance;
        // By area: 1/pdf(ω) = A·|cos θₓ|/(d²·P).
        let weight = by_solid_angle.unwrap_or_else(|| 0.5 * twice_area * ng.dot(wi).abs() / (d2 * pmf));
        if !(weight > 0.0 && weight.is_finite()) {
            return None;
        }
        let mut error = triangle_point_error(bary, [a, b, c]);
        if let Some(e) = placed_error {
            error += e;
        }
        let target = robust_origin(point, error, face_toward(ng, -to));
        Some(MeshSample { target, point, wi, distance, weight, emitter, prim, bary, ng })
    }

    /// Triangle `k` as seen from here, set up on its first draw.
    #[inline]
    fn seen(&mut self, k: usize) -> Option<&Seen> {
        let slot = match self.seen.iter().position(|s| s.as_ref().is_some_and(|(j, _)| *j == k)) {
            Some(i) => i,
            None => {
                let i = self.next;
                self.next = (i + 1) % SEEN;
                self.seen[i] = Some((k, self.light.seen(k, self.p)));
                i
            }
        };
        self.seen[slot].as_ref().and_then(|(_, s)| s.as_ref())
    }
}

/// A triangle's plane seen from a point, in f64: what finding where the point's rays
/// meet it shares.
#[derive(Clone, Copy, Debug)]
struct Plane {
    p: DVec3,
    a: DVec3,
    e0: DVec3,
    e1: DVec3,
    n: DVec3,
    /// (a − p)·n.
    height: f64,
    d00: f64,
    d01: f64,
    d11: f64,
    denom: f64,
}

impl Plane {
    /// The plane of `t` seen from `p`.
    fn new(p: Vec3, t: [Vec3; 3]) -> Self {
        let p = p.as_dvec3();
        let [a, b, c] = t.map(Vec3::as_dvec3);
        let (e0, e1) = (b - a, c - a);
        let n = e0.cross(e1);
        let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
        let denom = d00 * d11 - d01 * d01;
        Plane { p, a, e0, e1, n, height: (a - p).dot(n), d00, d01, d11, denom }
    }

    /// The barycentrics (clamped into the triangle) of where the ray from the point
    /// along the unit `w` meets the plane.
    fn hit(&self, w: DVec3) -> Option<[f32; 3]> {
        let Plane { p, a, e0, e1, n, height, d00, d01, d11, denom } = *self;
        let x = p + w * (height / w.dot(n));
        let v = x - a;
        let (d20, d21) = (v.dot(e0), v.dot(e1));
        let b1 = ((d11 * d20 - d01 * d21) / denom).max(0.0);
        let b2 = ((d00 * d21 - d01 * d20) / denom).max(0.0);
        let sum = b1 + b2;
        let (b1, b2) = if sum > 1.0 { (b1 / sum, b2 / sum) } else { (b1, b2) };
        let bary = [(1.0 - b1 - b2) as f32, b1 as f32, b2 as f32];
        bary.iter().all(|x| x.is_finite()).then_some(bary)
    }
}

#[cfg(test)]
#[path = "mesh_light_tests.rs"]
mod tests;
