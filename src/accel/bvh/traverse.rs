//! Stack-based traversal: closest hit and any hit.
//!
//! All children of a wide node are tested together, four boxes per SIMD
//! operation. For closest hits the nearest hit child by entry distance is visited
//! next and the others are pushed with their entry distances (farthest deepest),
//! so popped nodes beyond the current closest hit are skipped; occlusion rays take
//! them in slot order and stop at the first hit.
//!
//! The slab test is pbrt-v4's conservative one (Pharr, Jakob, Humphreys,
//! "Physically Based Rendering", 4th ed., §6.8.2 and §7.3.3): each axis's distances
//! carry at most three roundings, so the exit distance is scaled up and the entry
//! distance down by `2·γ₄` (one more rounding for the scaled reciprocal) and a ray
//! that touches a box is never culled. Zero direction components give infinite
//! reciprocals; the one undefined product, `0·∞` for an origin on a slab plane,
//! is NaN, and the comparisons below ignore it, leaving that slab unbounded.
//! No distance is compared against a fixed epsilon: only the ray's own range.

use glam::Vec4;

#[cfg(target_arch = "x86_64")]
use super::Kernel;
#[cfg(target_arch = "x86_64")]
use super::avx2::{self, Slab8, Watertight8};
use super::intersect::{Watertight, Watertight4, sphere};
#[cfg(target_arch = "x86_64")]
use super::nearest::nearest_triangle_avx2;
use super::nearest::{Found, TriangleHit, make_hit, nearest_sphere, nearest_triangle};
use super::node::{Block, GROUPS, LANES, WIDTH, WideNode};
use super::{Bvh, MAX_DEPTH, leaf};
use crate::geom::float::gamma;
use crate::geom::{Hit, Ray};

/// The per-ray constants of the slab test.
#[derive(Clone, Copy, Debug)]
pub(super) struct Slab {
    /// Per axis, the origin coordinate in all four lanes.
    o: [Vec4; 3],
    /// Per axis, `1/d` scaled down in magnitude (for entry distances), in all lanes.
    inv_near: [Vec4; 3],
    /// Per axis, `1/d` scaled up in magnitude (for exit distances), in all lanes.
    inv_far: [Vec4; 3],
    /// Direction sign per axis: where set, the near plane is the box's max.
    neg: [bool; 3],
    t_min: f32,
}

impl Slab {
    pub(super) fn new(ray: &Ray) -> Self {
        let inv = ray.d.recip();
        let (near, far) = (inv * SLAB_SCALE.0, inv * SLAB_SCALE.1);
        Slab {
            o: ray.o.to_array().map(Vec4::splat),
            inv_near: near.to_array().map(Vec4::splat),
            inv_far: far.to_array().map(Vec4::splat),
            neg: inv.to_array().map(|i| i < 0.0),
            t_min: ray.t_min,
        }
    }

    /// Tests the boxes of `node` against `[t_min, t_max]`: bit `i` of the mask is
    /// set when child `i` is hit, and entry `i` of the array is its entry distance.
    /// An unused slot (min = +∞, max = −∞) is never hit.
    #[inline(always)]
    pub(super) fn enter(&self, node: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        let mut mask = 0;
        let mut entry = [0.0; WIDTH];
        for (g, out) in entry.chunks_exact_mut(4).enumerate().take(GROUPS) {
            let mut lo = Vec4::splat(self.t_min);
            let mut hi = Vec4::splat(t_max);
            for a in 0..3 {
                let (near, far) =
                    if self.neg[a] { (node.max[a][g], node.min[a][g]) } else { (node.min[a][g], node.max[a][g]) };
                let tn = (near - self.o[a]) * self.inv_near[a];
                let tf = (far - self.o[a]) * self.inv_far[a];
                // `max`/`min` return their argument when `self` is NaN (SSE `maxps`/`minps`
                // and the scalar fallback alike), so a NaN lane (0·∞) leaves the bound as it is.
                lo = tn.max(lo);
                hi = tf.min(hi);
            }
            mask |= lo.cmple(hi).bitmask() << (4 * g);
            out.copy_from_slice(&lo.to_array());
        }
        (mask, entry)
    }
}

/// Entries of the traversal stack: the child's index or first primitive, its
/// primitive count (0 for interior nodes) and its entry distance.
type Entry = (u32, u32, f32);

/// The entry of the lowest child set in `mask`, which loses that bit.
#[inline(always)]
fn take(node: &WideNode, mask: &mut u32, t: &[f32; WIDTH]) -> Entry {
    let i = mask.trailing_zeros() as usize & (WIDTH - 1);
    *mask &= *mask - 1;
    (node.child[i], node.count[i], t[i])
}

/// Asks for the cache lines of `bytes` bytes from `p` (a hint: nothing is read).
#[inline(always)]
fn prefetch(p: *const u8, bytes: usize) {
    for line in (0..bytes).step_by(64) {
        #[cfg(target_arch = "x86_64")]
        avx2::prefetch(p.wrapping_add(line));
        #[cfg(not(target_arch = "x86_64"))]
        let _ = p;
    }
}

/// Starts fetching the children of `node` that `mask` says are hit (an interior
/// child's node, a leaf's first two blocks). Worth it when several are: the nearest is
/// needed next, the others overlap their cache misses with its subtree.
#[inline(always)]
pub(super) fn prefetch_children(node: &WideNode, mask: u32, nodes: &[WideNode], blocks: &[Block]) {
    let mut bits = mask;
    while bits != 0 {
        let i = bits.trailing_zeros() as usize & (WIDTH - 1);
        bits &= bits - 1;
        let (child, count) = (node.child[i] as usize, node.count[i]);
        if count == 0 {
            prefetch(nodes.as_ptr().wrapping_add(child).cast(), size_of::<WideNode>());
        } else {
            let (tb, sb) = leaf::parts(count);
            let bytes = (tb + sb).min(2) * size_of::<Block>();
            prefetch(blocks.as_ptr().wrapping_add(child).cast(), bytes);
        }
    }
}

/// Sorts a node's hit children on the stack by `distance`, farthest first, so that the
/// nearest comes off next (an insertion sort: at most [`WIDTH`] entries, mostly few).
#[inline(always)]
pub(super) fn nearest_last<E>(hits: &mut [E], distance: impl Fn(&E) -> f32) {
    for i in 1..hits.len() {
        let mut j = i;
        while j > 0 && distance(&hits[j - 1]) < distance(&hits[j]) {
            hits.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// Traversal stack size that any tree fits: at most `WIDTH − 1` entries per wide
/// level, and the wide tree is no deeper than the binary one (the batch and packet
/// traversals push at most as many per level).
pub(super) const STACK: usize = (WIDTH - 1) * MAX_DEPTH + WIDTH;

/// The slab test's reciprocal direction scaled down (entry distances) and up (exit
/// distances) by `2·γ₄` (see the module docs); every slab kernel takes them from here.
pub(super) const SLAB_SCALE: (f32, f32) = (1.0 - 2.0 * gamma(4), 1.0 + 2.0 * gamma(4));

/// Traversal stack kept on the thread's stack and zeroed per ray, or once for a batch
/// of single rays ([`Walker`]). Rays need far
/// fewer entries than their tree's worst case (`(WIDTH − 1)·depth + 1`, 92 for the
/// dragon): none of the bench's million primary, shadow or incoherent rays on the
/// dragon overflows 32 (with 16, 46 of 147k incoherent rays did). A ray that
/// would overflow it starts over with a [`STACK`]-long one.
const SHORT_STACK: usize = 32;

/// The short stack of a single ray's walk.
pub(super) type ShortStack = [Entry; SHORT_STACK];

/// An empty short stack. It is zeroed in the AVX2 kernels, with their 32-byte stores:
/// kept inside [`Walker`], or zeroed by their callers (which have no AVX2), it took a
/// call to `memset`, 20 more instructions per ray.
pub(super) const SHORT: ShortStack = [(0, 0, 0.0); SHORT_STACK];

/// What a single ray's walk needs besides the ray: the tree's arrays, viewed once (each
/// view of the huge-page arrays checks their layout), and a short stack, zeroed once.
/// A batch of single rays shares one ([`Bvh::closest_hit_each`]): on the bench's camera
/// rays (202k dragon, 256²) that took a ray from 679 to 631 instructions. A stack
/// entry is written before it is read, so what an earlier ray left is never seen.
pub(super) struct Walker<'a> {
    nodes: &'a [WideNode],
    blocks: &'a [Block],
    short: &'a mut ShortStack,
}

impl Bvh {
    /// A walker over this tree's arrays with the stack `short`.
    #[inline]
    pub(super) fn walker<'a>(&'a self, short: &'a mut ShortStack) -> Walker<'a> {
        Walker { nodes: &self.nodes, blocks: &self.blocks, short }
    }
}

#[cfg(test)]
thread_local! {
    /// Traversals on this thread that overflowed the short stack and started over.
    pub(super) static RESTARTS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

impl Bvh {
    /// The closest hit along `ray` (see [`crate::accel::Accel::intersect`]).
    #[inline]
    pub(super) fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let mut hit = None;
        self.closest_hit_into(ray, &mut hit);
        hit
    }

    /// True when `ray` is to be walked at all: a valid ray (see [`Ray::is_valid`]) in a
    /// tree with primitives. Other rays miss.
    #[inline(always)]
    fn traces(&self, ray: &Ray) -> bool {
        ray.is_valid() && self.primitives != 0
    }

    /// [`Bvh::closest_hit`] written into `out`. A batch passes its slots: the kernels
    /// store the hit there field by field, where returning it had the caller copy it
    /// on by 16-byte loads that cannot be forwarded from those stores and wait for
    /// them (55% of the single-ray `intersect_batch`'s own samples on the dragon's
    /// camera rays).
    #[allow(unsafe_code)] // calling the AVX2 kernel, on a CPU that has it
    pub(super) fn closest_hit_into(&self, ray: &Ray, out: &mut Option<Hit>) {
        if !self.traces(ray) {
            *out = None;
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Avx2 {
            // SAFETY: `kernel` is only ever a supported one (`Kernel::detect`,
            // `Bvh::set_kernel`), and `Avx2` is supported when the CPU has AVX2 and FMA.
            return unsafe { self.closest_hit_avx2(ray, out) };
        }
        let mut short = SHORT;
        self.closest_hit_portable(&mut self.walker(&mut short), ray, out);
    }

    /// [`Bvh::closest_hit_into`] for each of `rays` into `hits`, one ray after the
    /// other with one [`Walker`]: the arrays viewed and the short stack zeroed once for
    /// all of them, and the kernel chosen once. The same hits.
    #[allow(unsafe_code)] // calling the AVX2 kernel, on a CPU that has it
    pub(super) fn closest_hit_each(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Avx2 {
            // SAFETY: as in `closest_hit_into`: the CPU has AVX2 and FMA.
            return unsafe { self.closest_each_avx2(rays, hits) };
        }
        let mut short = SHORT;
        let mut walker = self.walker(&mut short);
        for (ray, hit) in rays.iter().zip(hits) {
            if !self.traces(ray) {
                *hit = None;
            } else {
                self.closest_hit_portable(&mut walker, ray, hit);
            }
        }
    }

    /// True when anything lies along `ray` (see [`crate::accel::Accel::occluded`]).
    #[allow(unsafe_code)] // calling the AVX2 kernel, on a CPU that has it
    pub(super) fn any_hit(&self, ray: &Ray) -> bool {
        if !self.traces(ray) {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Avx2 {
            // SAFETY: as in `closest_hit`: the CPU has AVX2 and FMA.
            return unsafe { self.any_hit_avx2(ray) };
        }
        let mut short = SHORT;
        self.any_hit_portable(&mut self.walker(&mut short), ray)
    }

    // Out of line: inlined, its stack frame made every ray's dispatch save and restore
    // six registers, the AVX2 kernel's rays too.
    #[inline(never)]
    fn closest_hit_portable(&self, walker: &mut Walker<'_>, ray: &Ray, out: &mut Option<Hit>) {
        let slab = Slab::new(ray);
        let mut wt4 = None;
        *out = Self::closest_with(
            walker,
            ray,
            #[inline(always)]
            |node, t_max| slab.enter(node, t_max),
            #[inline(always)]
            |triangles, t_min, t_best| {
                let wt4 = wt4.get_or_insert_with(|| Watertight4::new(&Watertight::new(ray.o, ray.d)));
                nearest_triangle(wt4, triangles, t_min, t_best)
            },
        );
    }

    // Out of line: inlined, its stack frame made every ray's dispatch save and restore
    // six registers, the AVX2 kernel's rays too.
    #[inline(never)]
    fn any_hit_portable(&self, walker: &mut Walker<'_>, ray: &Ray) -> bool {
        let slab = Slab::new(ray);
        let mut wt4 = None;
        Self::any_with(
            walker,
            ray,
            #[inline(always)]
            |node, t_max| slab.enter(node, t_max),
            |triangles, t_min, t_max| {
                let wt4 = wt4.get_or_insert_with(|| Watertight4::new(&Watertight::new(ray.o, ray.d)));
                triangles.iter().any(|b| wt4.block(b, t_min, t_max).mask != 0)
            },
        )
    }

    /// [`Bvh::closest_hit`] with the AVX2 kernels: each node's eight children in one
    /// test, a leaf's triangle blocks two at a time.
    ///
    /// The short stack is zeroed here, with AVX2's stores: zeroed by the caller, which
    /// has no AVX2, it took a call to `memset`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn closest_hit_avx2(&self, ray: &Ray, out: &mut Option<Hit>) {
        let mut short = SHORT;
        self.closest_avx2_with::<0>(&mut self.walker(&mut short), ray, out);
    }

    /// [`Bvh::closest_hit_each`] with the AVX2 kernels, the ray's kernel inlined.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn closest_each_avx2(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        let mut short = SHORT;
        let mut walker = self.walker(&mut short);
        for (ray, hit) in rays.iter().zip(hits) {
            if !self.traces(ray) {
                *hit = None;
            } else {
                self.closest_avx2_with::<4>(&mut walker, ray, hit);
            }
        }
    }

    /// [`Bvh::closest_hit_avx2`] with `walker` (`CALLER` as in [`Watertight8::blocks`]).
    ///
    /// The triangle test's per-ray constants (the watertight test's axes, shear and
    /// origin) are made at the first leaf with triangles, not before the walk: a ray
    /// that misses every triangle box, or meets only spheres, never pays for them, and
    /// the walk has eight fewer vectors to keep live. The constants are the same, so are
    /// the hits. On the lecture's spheres (BVH, 128² at 16 spp) this took the render
    /// from 1206.7M to 1165.7M instructions (closest hit −14%, any hit −31%).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn closest_avx2_with<const CALLER: u8>(&self, walker: &mut Walker<'_>, ray: &Ray, out: &mut Option<Hit>) {
        let slab = Slab8::new(ray);
        let mut wt8 = None;
        *out = Self::closest_with(
            walker,
            ray,
            #[inline(always)]
            |node, t_max| slab.enter(node, t_max),
            #[inline(always)]
            |triangles, t_min, t_best| {
                let wt8 = wt8.get_or_insert_with(|| Watertight8::new(&Watertight::new(ray.o, ray.d)));
                nearest_triangle_avx2::<CALLER>(wt8, triangles, t_min, t_best)
            },
        );
    }

    /// [`Bvh::any_hit`] with the AVX2 kernels.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn any_hit_avx2(&self, ray: &Ray) -> bool {
        let mut short = SHORT;
        let slab = Slab8::new(ray);
        let mut wt8 = None;
        Self::any_with(
            &mut self.walker(&mut short),
            ray,
            #[inline(always)]
            |node, t_max| slab.enter(node, t_max),
            #[inline(always)]
            |triangles, t_min, t_max| {
                let wt8 = wt8.get_or_insert_with(|| Watertight8::new(&Watertight::new(ray.o, ray.d)));
                triangles.chunks(2).any(|pair| match pair {
                    [lo, hi] => wt8.blocks::<1>(lo, hi, t_min, t_max).mask != 0,
                    // An odd last block, alone: 4-lane operations.
                    _ => wt8.block(&pair[0], t_min, t_max).mask != 0,
                })
            },
        )
    }

    /// The closest hit of a valid ray in a non-empty tree, with `enter` as the
    /// node test and `triangles(blocks, t_min, t_best)` as a leaf's triangle test
    /// (which shortens `t_best` to its nearest hit).
    #[inline(always)]
    fn closest_with(
        walker: &mut Walker<'_>,
        ray: &Ray,
        enter: impl Fn(&WideNode, f32) -> (u32, [f32; WIDTH]),
        mut triangles: impl FnMut(&[Block], f32, &mut f32) -> Option<TriangleHit>,
    ) -> Option<Hit> {
        let dd = ray.d.dot(ray.d);
        let t_min = ray.t_min;
        let mut t_best = ray.t_max.min(f32::MAX);
        let mut best: Option<Found> = None;
        let blocks = walker.blocks;
        Self::walk::<true>(
            walker,
            enter,
            &mut t_best,
            #[inline(always)]
            |first, tris, spheres, t_best| {
                // A leaf of spheres only leaves the triangle test unmade.
                if let Some((i, u, v)) = if tris.is_empty() { None } else { triangles(tris, t_min, t_best) } {
                    best = Some((first + i / LANES, i % LANES, u, v, false));
                }
                if let Some((i, lane)) = nearest_sphere(ray, dd, spheres, t_best) {
                    best = Some((first + tris.len() + i, lane, 0.0, 0.0, true));
                }
                false
            },
        );
        make_hit(ray, blocks, t_best, best)
    }

    /// Occlusion of a valid ray in a non-empty tree, with `enter` as the node test
    /// and `triangles(blocks, t_min, t_max)` as a leaf's triangle test.
    #[inline(always)]
    fn any_with(
        walker: &mut Walker<'_>,
        ray: &Ray,
        enter: impl Fn(&WideNode, f32) -> (u32, [f32; WIDTH]),
        mut triangles: impl FnMut(&[Block], f32, f32) -> bool,
    ) -> bool {
        let dd = ray.d.dot(ray.d);
        let (t_min, t_max) = (ray.t_min, ray.t_max.min(f32::MAX));
        let mut occluded = false;
        let mut t = t_max;
        Self::walk::<false>(
            walker,
            enter,
            &mut t,
            #[inline(always)]
            |_, tris, spheres, _| {
                occluded = (!tris.is_empty() && triangles(tris, t_min, t_max))
                    || spheres.iter().any(|b| {
                        (0..LANES).any(|lane| {
                            let (center, radius) = b.sphere(lane);
                            sphere(ray.o, ray.d, dd, center, radius, t_min, t_max).is_some()
                        })
                    });
                occluded
            },
        );
        occluded
    }

    /// Visits the leaves that the ray may hit within `[t_min, *t_max]`, calling
    /// `leaf(first, triangles, spheres, t_max)` with the leaf's first block index and
    /// its triangle and sphere blocks (from the walker's blocks); the callback shortens
    /// `*t_max` as it finds hits and returns true to stop. `ORDERED` visits nearer
    /// children first.
    #[inline(always)]
    fn walk<const ORDERED: bool>(
        walker: &mut Walker<'_>,
        enter: impl Fn(&WideNode, f32) -> (u32, [f32; WIDTH]),
        t_max: &mut f32,
        mut leaf: impl FnMut(usize, &[Block], &[Block], &mut f32) -> bool,
    ) {
        let (nodes, blocks) = (walker.nodes, walker.blocks);
        if nodes.is_empty() {
            return;
        }
        // The walker's short stack, enough for nearly every ray (whatever a previous
        // ray left in it is written over before it is read). A ray that would overflow
        // it starts over with one that any tree fits, keeping what it found: a closest
        // hit's range stays shortened (its leaves test again, finding the same hits,
        // none nearer), and an occlusion ray that starts over has found nothing. One
        // call of `walk_in`, so that the traversal and its leaf test are compiled once
        // (and inline).
        let mut long: Vec<Entry> = Vec::new();
        loop {
            let stack: &mut [Entry] = if long.is_empty() { walker.short } else { &mut long };
            if Self::walk_in::<ORDERED>(nodes, blocks, stack, &enter, t_max, &mut leaf) {
                return;
            }
            debug_assert!(long.is_empty(), "a tree deeper than MAX_DEPTH");
            #[cfg(test)]
            RESTARTS.with(|r| r.set(r.get() + 1));
            long = vec![(0, 0, 0.0); STACK];
        }
    }

    /// [`Bvh::walk`] with `stack`: returns false, having stopped, when a node's hit
    /// children might not fit in it. Never does so when `stack` is long enough for
    /// the tree: `(WIDTH − 1)·depth + 1` entries for a wide tree `depth` levels deep
    /// (each level pushes all but one of its hit children).
    #[inline(always)]
    fn walk_in<const ORDERED: bool>(
        nodes: &[WideNode],
        blocks: &[Block],
        stack: &mut [Entry],
        enter: &impl Fn(&WideNode, f32) -> (u32, [f32; WIDTH]),
        t_max: &mut f32,
        leaf: &mut impl FnMut(usize, &[Block], &[Block], &mut f32) -> bool,
    ) -> bool {
        let mut sp = 0;
        let mut cur: Entry = (0, 0, 0.0);
        loop {
            let (offset, count) = (cur.0 as usize, cur.1);
            if count > 0 {
                let (triangles, spheres) = leaf::parts(count);
                let (tri, sph) = blocks[offset..offset + triangles + spheres].split_at(triangles);
                if leaf(offset, tri, sph, t_max) {
                    return true;
                }
            } else {
                let node = &nodes[offset];
                let (mut mask, t) = enter(node, *t_max);
                if mask != 0 {
                    // With several children hit, start fetching them all now; a lone
                    // hit child is loaded right away anyway.
                    if mask & (mask - 1) != 0 {
                        prefetch_children(node, mask, nodes, blocks);
                    }
                    // One child hit (the common case): visit it; two: the nearer
                    // first; more: sort them on the stack, farthest deepest.
                    let a = take(node, &mut mask, &t);
                    if mask == 0 {
                        cur = a;
                        continue;
                    }
                    // All hit children go on the stack (and the nearest comes off).
                    if sp + WIDTH > stack.len() {
                        return false;
                    }
                    let b = take(node, &mut mask, &t);
                    if mask == 0 {
                        let (near, far) = if ORDERED && b.2 < a.2 { (b, a) } else { (a, b) };
                        stack[sp] = far;
                        sp += 1;
                        cur = near;
                        continue;
                    }
                    let base = sp;
                    stack[sp] = a;
                    stack[sp + 1] = b;
                    sp += 2;
                    while mask != 0 {
                        stack[sp] = take(node, &mut mask, &t);
                        sp += 1;
                    }
                    if ORDERED {
                        nearest_last(&mut stack[base..sp], |e| e.2);
                    }
                    sp -= 1;
                    cur = stack[sp];
                    continue;
                }
            }
            // Pop the next node that may still hold a closer hit.
            loop {
                if sp == 0 {
                    return true;
                }
                sp -= 1;
                cur = stack[sp];
                if !ORDERED || cur.2 <= *t_max {
                    break;
                }
            }
        }
    }
}
