//! Stack-based traversal: closest hit and any hit.
//!
//! An interior node's two children are tested together (they share a cache line);
//! the nearer one by entry distance is visited first and the other pushed with its
//! entry distance, so popped nodes beyond the current closest hit are skipped.
//!
//! The slab test is pbrt-v4's conservative one (Pharr, Jakob, Humphreys,
//! "Physically Based Rendering", 4th ed., §6.8.2 and §7.3.3): each axis's distances
//! carry at most three roundings, so the exit distance is scaled up and the entry
//! distance down by `2·γ₄` (one more rounding for the scaled reciprocal) and a ray
//! that touches a box is never culled. Zero direction components give infinite
//! reciprocals; the one undefined product, `0·∞` for an origin on a slab plane,
//! is NaN, and the comparisons below ignore it, leaving that slab unbounded.
//! No distance is compared against a fixed epsilon: only the ray's own range.

use glam::{Vec3, Vec4, Vec4Swizzles};

use super::intersect::{Watertight, sphere, sphere_normal};
use super::{Bvh, MAX_DEPTH, NodePair, Prim, PrimKind};
use crate::accel::{Hit, triangle_normal};
use crate::geom::Ray;
use crate::geom::float::gamma;

/// The per-ray constants of the slab test.
#[derive(Clone, Copy, Debug)]
struct Slab {
    /// Per axis, the origin coordinate in all four lanes.
    o: [Vec4; 3],
    /// Per axis, `(inv_near, inv_near, −inv_far, −inv_far)`, where `inv_near` is
    /// `1/d` scaled down in magnitude (for entry distances) and `inv_far` scaled up
    /// (for exit distances). Exit distances come out negated, so that one
    /// NaN-ignoring max per axis gathers entries and exits alike.
    inv: [Vec4; 3],
    /// Direction sign per axis: where set, the near plane is the box's max.
    neg: [bool; 3],
    t_min: f32,
}

impl Slab {
    fn new(ray: &Ray) -> Self {
        let inv = ray.d.recip();
        let (near, far) = (inv * (1.0 - 2.0 * gamma(4)), inv * (1.0 + 2.0 * gamma(4)));
        Slab {
            o: ray.o.to_array().map(Vec4::splat),
            inv: [0, 1, 2].map(|k| Vec4::new(near[k], near[k], -far[k], -far[k])),
            neg: inv.to_array().map(|i| i < 0.0),
            t_min: ray.t_min,
        }
    }

    /// Tests both boxes of `pair` against `[t_min, t_max]`: bit `i` of the mask is
    /// set when child `i` is hit, and lane `i` of the vector is its entry distance.
    /// An empty box (min = +∞, max = −∞) is never hit.
    #[inline(always)]
    fn enter_pair(&self, pair: &NodePair, t_max: f32) -> (u32, Vec4) {
        let mut acc = Vec4::new(self.t_min, self.t_min, -t_max, -t_max);
        for a in 0..3 {
            // Lanes: (near₀, near₁, far₀, far₁).
            let planes = if self.neg[a] { pair.planes[a].zwxy() } else { pair.planes[a] };
            let t = (planes - self.o[a]) * self.inv[a];
            // Written so that a NaN lane (0·∞) leaves the bound as it is.
            acc = Vec4::select(t.cmpgt(acc), t, acc);
        }
        // Hit where entry ≤ exit (lanes 0, 1 against the negated exits in 2, 3).
        (acc.cmple(-acc.zwxy()).bitmask() & 3, acc)
    }
}

impl Bvh {
    /// The closest hit along `ray` (see [`crate::accel::Accel::intersect`]).
    pub(super) fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        if !ray.is_valid() || self.prims.is_empty() {
            return None;
        }
        let slab = Slab::new(ray);
        let wt = Watertight::new(ray.o, ray.d);
        let dd = ray.d.dot(ray.d);
        let t_min = ray.t_min;
        let mut t_best = ray.t_max.min(f32::MAX);
        let mut best: Option<(usize, f32, f32)> = None;
        self.walk::<true>(&slab, &mut t_best, |first, prims, t_best| {
            for (i, p) in prims.iter().enumerate() {
                match p.kind {
                    PrimKind::Triangle => {
                        if let Some((t, u, v)) = wt.triangle(&p.v, t_min, *t_best) {
                            *t_best = t;
                            best = Some((first + i, u, v));
                        }
                    }
                    PrimKind::Sphere => {
                        let center = Vec3::from_array(p.v[0]);
                        if let Some(t) = sphere(ray.o, ray.d, dd, center, p.v[1][0], t_min, *t_best) {
                            *t_best = t;
                            best = Some((first + i, 0.0, 0.0));
                        }
                    }
                }
            }
            false
        });
        let (i, u, v) = best?;
        let p = &self.prims[i];
        let ng = match p.kind {
            PrimKind::Triangle => triangle_normal(p.v[0].into(), p.v[1].into(), p.v[2].into()),
            PrimKind::Sphere => sphere_normal(ray.o, ray.d, t_best, p.v[0].into()),
        };
        Some(Hit { t: t_best, u, v, ng, geom_id: p.geom_id, prim_id: p.prim_id })
    }

    /// True when anything lies along `ray` (see [`crate::accel::Accel::occluded`]).
    pub(super) fn any_hit(&self, ray: &Ray) -> bool {
        if !ray.is_valid() || self.prims.is_empty() {
            return false;
        }
        let slab = Slab::new(ray);
        let wt = Watertight::new(ray.o, ray.d);
        let dd = ray.d.dot(ray.d);
        let (t_min, t_max) = (ray.t_min, ray.t_max.min(f32::MAX));
        let mut occluded = false;
        let mut t = t_max;
        self.walk::<false>(&slab, &mut t, |_, prims, _| {
            occluded = prims.iter().any(|p| match p.kind {
                PrimKind::Triangle => wt.triangle(&p.v, t_min, t_max).is_some(),
                PrimKind::Sphere => sphere(ray.o, ray.d, dd, p.v[0].into(), p.v[1][0], t_min, t_max).is_some(),
            });
            occluded
        });
        occluded
    }

    /// Visits the leaves that the ray may hit within `[t_min, *t_max]`, calling
    /// `leaf(first, prims, t_max)`; the callback shortens `*t_max` as it finds hits
    /// and returns true to stop. `ORDERED` visits nearer children first.
    #[inline(always)]
    fn walk<const ORDERED: bool>(
        &self,
        slab: &Slab,
        t_max: &mut f32,
        mut leaf: impl FnMut(usize, &[Prim], &mut f32) -> bool,
    ) {
        if slab.enter_pair(&self.root_pair, *t_max).0 & 1 == 0 {
            return;
        }
        let mut stack = [(0u32, 0.0f32); MAX_DEPTH];
        let mut sp = 0;
        let (mut offset, mut count) = (self.root.offset as usize, self.root.count as usize);
        loop {
            if count > 0 {
                if leaf(offset, &self.prims[offset..offset + count], t_max) {
                    return;
                }
            } else {
                let pair = &self.pairs[offset];
                let (mask, t) = slab.enter_pair(pair, *t_max);
                let next = match mask {
                    3 => {
                        let (near, far, t_far) = if ORDERED && t.y < t.x { (1, 0, t.x) } else { (0, 1, t.y) };
                        stack[sp] = ((2 * offset + far) as u32, t_far);
                        sp += 1;
                        Some(near)
                    }
                    1 => Some(0),
                    2 => Some(1),
                    _ => None,
                };
                if let Some(i) = next {
                    (offset, count) = (pair.offset[i] as usize, pair.count[i] as usize);
                    continue;
                }
            }
            // Pop the next node that may still hold a closer hit.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                let (i, t) = stack[sp];
                if t <= *t_max {
                    let pair = &self.pairs[i as usize >> 1];
                    let side = i as usize & 1;
                    (offset, count) = (pair.offset[side] as usize, pair.count[side] as usize);
                    break;
                }
            }
        }
    }
}
