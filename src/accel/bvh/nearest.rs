//! A leaf's nearest hits, for the closest-hit walks (single rays, packets): its
//! nearest triangle with either kernel, its nearest sphere, and the [`Hit`] of what a
//! search found.

#[cfg(target_arch = "x86_64")]
use super::avx2::{self, Watertight8};
use super::intersect::{Hits4, Watertight4, sphere, sphere_normal};
use super::node::{Block, LANES};
use crate::geom::{Hit, Ray, triangle_normal};

/// The lowest lane of `mask` among those with the smallest `t`. `mask` must not be 0.
#[inline(always)]
fn nearest(mask: u32, t: &[f32]) -> usize {
    debug_assert_ne!(mask, 0, "nearest of no lanes");
    let mut lane = mask.trailing_zeros() as usize;
    let mut rest = mask & (mask - 1);
    while rest != 0 {
        let l = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        if t[l] < t[lane] {
            lane = l;
        }
    }
    lane
}

/// A leaf's nearest triangle hit: the lane's index in the leaf's triangle blocks
/// (`LANES·block + lane`) and its barycentrics `(u, v)`; the hit distance is in
/// the `t_best` that found it.
pub(super) type TriangleHit = (usize, f32, f32);

/// The closest hit found so far: its block, lane, barycentrics `(u, v)` and whether
/// it is a sphere; the distance is in the search's `t_best`.
pub(super) type Found = (usize, usize, f32, f32, bool);

/// A leaf's nearest triangle hit within `[t_min, *t_best]` with the portable kernel,
/// one block at a time; shortens `t_best` to it.
#[inline(always)]
pub(super) fn nearest_triangle(
    wt4: &Watertight4,
    triangles: &[Block],
    t_min: f32,
    t_best: &mut f32,
) -> Option<TriangleHit> {
    let mut best = None;
    for (i, block) in triangles.iter().enumerate() {
        best = nearest_of_block(&wt4.block(block, t_min, *t_best), LANES * i, t_best).or(best);
    }
    best
}

/// The nearest of a block's `hits`, if any, as the hit of index `first + lane`;
/// shortens `t_best` to it.
#[inline(always)]
fn nearest_of_block(hits: &Hits4, first: usize, t_best: &mut f32) -> Option<TriangleHit> {
    if hits.mask == 0 {
        return None;
    }
    let t = hits.t.to_array();
    let lane = nearest(hits.mask, &t);
    *t_best = t[lane];
    let det = hits.det.to_array()[lane];
    Some((first + lane, hits.v.to_array()[lane] / det, hits.w.to_array()[lane] / det))
}

/// [`nearest_triangle`] with the AVX2 kernel, two blocks at a time, giving the same
/// hit. `CALLER` makes one instance per call site (see [`Watertight8::blocks`]), so
/// that each is inlined.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) fn nearest_triangle_avx2<const CALLER: u8>(
    wt8: &Watertight8,
    triangles: &[Block],
    t_min: f32,
    t_best: &mut f32,
) -> Option<TriangleHit> {
    let mut best = None;
    for (i, pair) in triangles.chunks(2).enumerate() {
        let [lo, hi] = pair else {
            // An odd last block, alone: 4-lane operations.
            best = nearest_of_block(&wt8.block(&pair[0], t_min, *t_best), 8 * i, t_best).or(best);
            continue;
        };
        let hits = wt8.blocks::<CALLER>(lo, hi, t_min, *t_best);
        if hits.mask != 0 {
            let t = avx2::lanes(hits.t);
            // The one-block-at-a-time loop tests the second block up to the
            // first one's hit, inclusive: in a tie the second block wins.
            let lane = match (hits.mask & 0xf, hits.mask & 0xf0) {
                (0, hi) => nearest(hi, &t),
                (lo, 0) => nearest(lo, &t),
                (lo, hi) => {
                    let (first, second) = (nearest(lo, &t), nearest(hi, &t));
                    if t[second] <= t[first] { second } else { first }
                }
            };
            *t_best = t[lane];
            let det = avx2::lanes(hits.det)[lane];
            best = Some((8 * i + lane, avx2::lanes(hits.v)[lane] / det, avx2::lanes(hits.w)[lane] / det));
        }
    }
    best
}

/// A leaf's nearest sphere hit within `[ray.t_min, *t_best]` (`dd = d·d`): its block
/// among `spheres` and its lane; shortens `t_best` to it.
#[inline(always)]
pub(super) fn nearest_sphere(ray: &Ray, dd: f32, spheres: &[Block], t_best: &mut f32) -> Option<(usize, usize)> {
    let mut best = None;
    for (i, block) in spheres.iter().enumerate() {
        for lane in 0..LANES {
            let (center, radius) = block.sphere(lane);
            if let Some(t) = sphere(ray.o, ray.d, dd, center, radius, ray.t_min, *t_best) {
                *t_best = t;
                best = Some((i, lane));
            }
        }
    }
    best
}

/// The [`Hit`] of a closest-hit search that ended with `t_best` and `best`, or none.
#[inline(always)]
pub(super) fn make_hit(ray: &Ray, blocks: &[Block], t_best: f32, best: Option<Found>) -> Option<Hit> {
    let (b, lane, u, v, is_sphere) = best?;
    let block = &blocks[b];
    let ng = if is_sphere {
        sphere_normal(ray.o, ray.d, t_best, block.sphere(lane).0)
    } else {
        let [p0, p1, p2] = block.triangle(lane);
        triangle_normal(p0.into(), p1.into(), p2.into())
    };
    Some(Hit { t: t_best, u, v, ng, geom_id: block.geom_id[lane], prim_id: block.prim_id[lane] })
}
