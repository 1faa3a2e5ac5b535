//! Closest hits of a packet of rays in one traversal: a tile's camera rays start at one
//! point and fan out a little, so they visit nearly the same nodes (Embree's
//! `rtcIntersect8` is its counterpart).
//!
//! Up to [`PACKET`] rays walk the tree together, one per SIMD lane. At a wide node each
//! used child's box is tested against every ray still in the entry at once, lane by
//! lane exactly the single-ray slab test of that child (`traverse::Slab`, `Slab8`:
//! same planes, same operations in the same order, the ray's own `[t_min, t_best]`);
//! when the rays' direction signs differ, a blend picks each lane's near and far
//! planes. The hit children are visited nearest first by the smallest entry distance
//! among their rays, the others pushed with the mask of the rays that entered them and
//! each ray's entry distance, so that a popped entry drops the rays whose closest hit
//! is already nearer than its box. A lone ray left in an entry tests all the node's
//! children at once with its own single-ray test instead (on the dragon's camera
//! rays, one thread, packets took 1.04–1.13× the rate of single rays this way, 1.00×
//! without it, and 0.86–0.97× testing every ray alone at every node, as `batch.rs`
//! does). Once single rays wrote their hits straight into a batch's slots (as packets
//! do), that lead went: packets traced at 0.97–0.99 their rate, and once a batch of
//! single rays shared its walker (the arrays' views and the short stack), 0.71–0.95.
//! Since a node's hit children go straight onto the stack, each ray's constants are
//! made when first needed and a batch's packets share one stack, packets trace the
//! dragon's camera rays at 1.04–1.06 the rate of single rays and 0.85–0.87 that of
//! Embree's 8-wide packets (three runs each at 1 and 2 threads). Renders still take
//! single rays: in a tie (two primitives at exactly the same distance) a packet may
//! keep the other one. What is left is the leaf: each ray of the mask runs the
//! single-ray leaf tests (`nearest::nearest_triangle`, `nearest_sphere`) with its own
//! `t_best`; one triangle against the whole packet is the next step.
//!
//! A ray thus finds every hit its own traversal finds, with the same bits (t, u, v,
//! normal), and keeps the nearest: the hits are [`Bvh::closest_hit`]'s, except that
//! of two primitives hit at exactly the same distance the one tested last wins, and
//! the packet may test leaves in another order than the ray alone. A packet that
//! would overflow the short stack starts over with a long one, keeping what its rays
//! found, as single rays do.

use std::array;
use std::cell::OnceCell;

#[cfg(target_arch = "x86_64")]
use super::Kernel;
#[cfg(target_arch = "x86_64")]
use super::avx2::{self, Slab8, SlabPacket8, Watertight8};
use super::batch::{bits, valid_mask};
use super::intersect::{Watertight, Watertight4};
#[cfg(target_arch = "x86_64")]
use super::nearest::nearest_triangle_avx2;
use super::nearest::{Found, TriangleHit, make_hit, nearest_sphere, nearest_triangle};
use super::node::{Block, LANES, WIDTH, WideNode};
use super::traverse::{SLAB_SCALE, STACK, Slab, nearest_last, prefetch_children};
use super::{Bvh, leaf};
use crate::geom::{Hit, Ray};

/// Rays per packet: one per lane of an AVX2 register.
pub const PACKET: usize = 8;

/// A stack entry: a child (node index, or first block of a leaf), its leaf code (0
/// for interior nodes), the rays that entered its box, the smallest of their entry
/// distances, and each one's.
#[derive(Clone, Copy, Debug)]
struct Entry {
    child: u32,
    count: u32,
    mask: u32,
    near: f32,
    lo: [f32; PACKET],
}

impl Entry {
    const ROOT: Entry = Entry { child: 0, count: 0, mask: 0, near: 0.0, lo: [0.0; PACKET] };
}

/// The stack kept on the thread's stack for a batch's packets, as long as a single
/// ray's; a packet that would overflow it starts over with a [`STACK`]-long one.
const SHORT_STACK: usize = 32;

/// A batch's short stack.
type ShortStack = [Entry; SHORT_STACK];

#[cfg(test)]
thread_local! {
    /// Packets on this thread that overflowed the short stack and started over.
    pub(super) static PACKET_RESTARTS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Where a node's hit children go: the [`WIDTH`] stack entries from the top, how many
/// are written, and the slots they come from. They are written straight onto the stack
/// and sorted there; built in an array of their own, then copied, they took 12
/// stores a node to clear it and a copy of each child.
struct Children<'s> {
    out: &'s mut [Entry],
    k: usize,
    slots: u32,
}

impl Bvh {
    /// [`Bvh::closest_hit`] for each of `rays` into `hits`, [`PACKET`] rays per
    /// traversal, all of them with one short stack (cleared once, not per packet).
    #[allow(unsafe_code)] // calling the AVX2 kernel, on a CPU that has it
    pub(super) fn closest_hit_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Avx2 {
            // SAFETY: `kernel` is only ever a supported one (`Kernel::detect`,
            // `Bvh::set_kernel`), and `Avx2` is supported when the CPU has AVX2 and FMA.
            return unsafe { self.closest_packets_avx2(rays, hits) };
        }
        let mut short = [Entry::ROOT; SHORT_STACK];
        for (rays, hits) in rays.chunks(PACKET).zip(hits.chunks_mut(PACKET)) {
            if let Some(active) = self.packet_active(rays, hits) {
                self.closest_packet_portable(rays, active, hits, &mut short);
            }
        }
    }

    /// [`Self::closest_hit_packets`] with the AVX2 kernels, each packet's inlined.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn closest_packets_avx2(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        let mut short = [Entry::ROOT; SHORT_STACK];
        for (rays, hits) in rays.chunks(PACKET).zip(hits.chunks_mut(PACKET)) {
            if let Some(active) = self.packet_active(rays, hits) {
                self.closest_packet_avx2(rays, active, hits, &mut short);
            }
        }
    }

    /// Clears the packet's `hits` and gives its valid rays' lanes, or none when nothing
    /// is to be traced (no valid ray, or an empty tree).
    #[inline(always)]
    fn packet_active(&self, rays: &[Ray], hits: &mut [Option<Hit>]) -> Option<u32> {
        hits.fill(None);
        let active = valid_mask(rays);
        (active != 0 && self.primitives != 0 && !self.nodes.is_empty()).then_some(active)
    }

    /// One packet of [`Self::closest_hit_packets`] with the portable kernels.
    fn closest_packet_portable(&self, rays: &[Ray], active: u32, hits: &mut [Option<Hit>], short: &mut ShortStack) {
        let ray = |i: usize| &rays[i.min(rays.len() - 1)];
        let slab = PacketSlab::new(ray);
        // Each ray's own slab and triangle constants, made when first needed.
        let single: [OnceCell<Slab>; PACKET] = array::from_fn(|_| OnceCell::new());
        let wt4: [OnceCell<Watertight4>; PACKET] = array::from_fn(|_| OnceCell::new());
        self.packet_with(
            rays,
            active,
            #[inline(always)]
            |node, lanes, t_best, out| {
                if lanes & (lanes - 1) == 0 {
                    let slab = |r: usize| single[r].get_or_init(|| Slab::new(ray(r)));
                    return per_ray(lanes, |r| slab(r).enter(node, t_best[r]), node, out);
                }
                slab.children(node, lanes, t_best, out);
            },
            #[inline(always)]
            |lo, t_best| (0..PACKET).filter(|&r| lo[r] <= t_best[r]).fold(0, |m, r| m | 1 << r),
            #[inline(always)]
            |r, triangles, t_min, t_best| {
                let wt4 = wt4[r].get_or_init(|| Watertight4::new(&Watertight::new(ray(r).o, ray(r).d)));
                nearest_triangle(wt4, triangles, t_min, t_best)
            },
            (hits, short),
        );
    }

    /// One packet of [`Self::closest_hit_packets`] with the AVX2 kernels: a child
    /// against all eight rays in one test, a ray's leaf triangles two blocks at a time.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn closest_packet_avx2(&self, rays: &[Ray], active: u32, hits: &mut [Option<Hit>], short: &mut ShortStack) {
        use std::arch::x86_64::{_CMP_LE_OQ, _mm256_cmp_ps, _mm256_movemask_ps};
        let ray = |i: usize| &rays[i.min(rays.len() - 1)];
        let slab = SlabPacket8::new(ray);
        let shared = slab.signs.iter().all(|s| s & active == 0 || s & active == active);
        let shared = shared.then(|| (0..3).fold(0, |m, a| m | u32::from(slab.signs[a] & active != 0) << a));
        // Each ray's own slab and triangle constants, made when first needed: a ray
        // that reaches no leaf, or never walks alone, never makes them.
        let wt8: [OnceCell<Watertight8>; PACKET] = array::from_fn(|_| OnceCell::new());
        let single: [OnceCell<Slab8>; PACKET] = array::from_fn(|_| OnceCell::new());
        self.packet_with(
            rays,
            active,
            #[inline(always)]
            |node, lanes, t_best, out| {
                if lanes & (lanes - 1) == 0 {
                    let slab = |r: usize| single[r].get_or_init(|| Slab8::new(ray(r)));
                    return per_ray(lanes, |r| slab(r).enter(node, t_best[r]), node, out);
                }
                let tb = avx2::from_lanes(t_best);
                for slot in 0..used_slots(node) {
                    let (mask, lo) = slab.enter(node, slot, tb, shared);
                    let mask = mask & lanes;
                    if mask != 0 {
                        push_child(out, node, slot, mask, avx2::lanes(lo));
                    }
                }
            },
            #[inline(always)]
            |lo, t_best| {
                let le = _mm256_cmp_ps::<_CMP_LE_OQ>(avx2::from_lanes(lo), avx2::from_lanes(t_best));
                _mm256_movemask_ps(le) as u32
            },
            #[inline(always)]
            |r, triangles, t_min, t_best| {
                let wt8 = wt8[r].get_or_init(|| Watertight8::new(&Watertight::new(ray(r).o, ray(r).d)));
                nearest_triangle_avx2::<3>(wt8, triangles, t_min, t_best)
            },
            (hits, short),
        );
    }

    /// The traversal of the rays of `active` (valid ones) in a non-empty tree:
    /// `children(node, lanes, t_best)` tests a node's children against the rays of
    /// `lanes`, `cull(lo, t_best)` gives the lanes whose entry distance is within
    /// their `t_best`, `triangles(ray, blocks, t_min, t_best)` is a ray's leaf
    /// triangle test. Writes each active ray's hit into `hits`.
    #[inline(always)]
    fn packet_with(
        &self,
        rays: &[Ray],
        active: u32,
        children: impl Fn(&WideNode, u32, &[f32; PACKET], &mut Children<'_>),
        cull: impl Fn(&[f32; PACKET], &[f32; PACKET]) -> u32,
        triangles: impl Fn(usize, &[Block], f32, &mut f32) -> Option<TriangleHit>,
        (hits, short): (&mut [Option<Hit>], &mut ShortStack),
    ) {
        let (nodes, blocks): (&[WideNode], &[Block]) = (&self.nodes, &self.blocks);
        let mut t_best: [f32; PACKET] = array::from_fn(|i| rays.get(i).map_or(0.0, |r| r.t_max.min(f32::MAX)));
        let mut best: [Option<Found>; PACKET] = [None; PACKET];
        let mut long: Vec<Entry> = Vec::new();
        loop {
            // The batch's short stack: an entry is written before it is read.
            let stack: &mut [Entry] = if long.is_empty() { short } else { &mut long };
            let kernels = (&children, &cull, &triangles);
            if Self::packet_in(nodes, blocks, rays, active, kernels, stack, (&mut t_best, &mut best)) {
                break;
            }
            debug_assert!(long.is_empty(), "a tree deeper than MAX_DEPTH");
            #[cfg(test)]
            PACKET_RESTARTS.with(|r| r.set(r.get() + 1));
            long = vec![Entry::ROOT; STACK];
        }
        for r in bits(active) {
            hits[r] = make_hit(&rays[r], blocks, t_best[r], best[r]);
        }
    }

    /// [`Self::packet_with`] with `stack`: returns false, having stopped, when a node's
    /// hit children might not fit in it (what the rays found so far is kept).
    #[inline(always)]
    fn packet_in<C, K, T>(
        nodes: &[WideNode],
        blocks: &[Block],
        rays: &[Ray],
        active: u32,
        (children, cull, triangles): (&C, &K, &T),
        stack: &mut [Entry],
        (t_best, best): (&mut [f32; PACKET], &mut [Option<Found>; PACKET]),
    ) -> bool
    where
        C: Fn(&WideNode, u32, &[f32; PACKET], &mut Children<'_>),
        K: Fn(&[f32; PACKET], &[f32; PACKET]) -> u32,
        T: Fn(usize, &[Block], f32, &mut f32) -> Option<TriangleHit>,
    {
        let mut sp = 0;
        let mut cur = Entry::ROOT;
        let mut lanes = active;
        loop {
            if cur.count > 0 {
                let (tn, sn) = leaf::parts(cur.count);
                let first = cur.child as usize;
                let (tris, spheres) = blocks[first..first + tn + sn].split_at(tn);
                for r in bits(lanes) {
                    let ray = &rays[r];
                    if let Some((i, u, v)) = triangles(r, tris, ray.t_min, &mut t_best[r]) {
                        best[r] = Some((first + i / LANES, i % LANES, u, v, false));
                    }
                    if !spheres.is_empty() {
                        if let Some((i, lane)) = nearest_sphere(ray, ray.d.dot(ray.d), spheres, &mut t_best[r]) {
                            best[r] = Some((first + tn + i, lane, 0.0, 0.0, true));
                        }
                    }
                }
            } else {
                let node = &nodes[cur.child as usize];
                // Room for every child the node may have hit.
                if sp + WIDTH > stack.len() {
                    return false;
                }
                let mut hit = Children { out: &mut stack[sp..sp + WIDTH], k: 0, slots: 0 };
                children(node, lanes, t_best, &mut hit);
                let (k, slots) = (hit.k, hit.slots);
                if k > 0 {
                    if k > 1 {
                        prefetch_children(node, slots, nodes, blocks);
                        nearest_last(&mut stack[sp..sp + k], |e| e.near);
                    }
                    // The nearest comes off; the others stay, farthest deepest.
                    sp += k - 1;
                    cur = stack[sp];
                    lanes = cur.mask;
                    continue;
                }
            }
            // Pop the next entry that some ray may still hit nearer than its closest hit.
            loop {
                if sp == 0 {
                    return true;
                }
                sp -= 1;
                cur = stack[sp];
                lanes = cur.mask & cull(&cur.lo, t_best);
                if lanes != 0 {
                    break;
                }
            }
        }
    }
}

/// The children of `node` that the rays of `lanes` hit, each ray testing all of them
/// at once with `enter(ray)` (its hit mask and entry distances, `Slab8::enter`).
#[inline(always)]
fn per_ray(lanes: u32, enter: impl Fn(usize) -> (u32, [f32; WIDTH]), node: &WideNode, out: &mut Children<'_>) {
    let mut masks = [0u32; WIDTH];
    let mut lo = [[0.0f32; PACKET]; WIDTH];
    for r in bits(lanes) {
        let (m, entry) = enter(r);
        for slot in bits(m) {
            masks[slot & (WIDTH - 1)] |= 1 << r;
            lo[slot & (WIDTH - 1)][r] = entry[slot & (WIDTH - 1)];
        }
    }
    for slot in 0..WIDTH {
        if masks[slot] != 0 {
            push_child(out, node, slot, masks[slot], lo[slot]);
        }
    }
}

/// The used child slots of `node`: they come first, and an unused one has an empty box
/// (min = +∞).
#[inline(always)]
fn used_slots(node: &WideNode) -> usize {
    let min_x: &[f32; WIDTH] = bytemuck::cast_ref(&node.min[0]);
    min_x.iter().take_while(|&&x| x != f32::INFINITY).count()
}

/// Adds child `slot` of `node`, entered by the rays of `mask` at distances `lo`, to `out`.
#[inline(always)]
fn push_child(out: &mut Children<'_>, node: &WideNode, slot: usize, mask: u32, lo: [f32; PACKET]) {
    let near = bits(mask).fold(f32::INFINITY, |n, r| if lo[r] < n { lo[r] } else { n });
    out.out[out.k & (WIDTH - 1)] = Entry { child: node.child[slot], count: node.count[slot], mask, near, lo };
    out.k += 1;
    out.slots |= 1 << slot;
}

/// The portable kernel's per-ray constants of the slab test, lane by lane
/// (`traverse::Slab`'s for each ray).
struct PacketSlab {
    o: [[f32; PACKET]; 3],
    inv_near: [[f32; PACKET]; 3],
    inv_far: [[f32; PACKET]; 3],
    neg: [[bool; PACKET]; 3],
    t_min: [f32; PACKET],
}

impl PacketSlab {
    fn new<'a>(ray: impl Fn(usize) -> &'a Ray) -> Self {
        let inv: [[f32; 3]; PACKET] = array::from_fn(|i| ray(i).d.recip().to_array());
        let (sn, sf) = SLAB_SCALE;
        PacketSlab {
            o: array::from_fn(|a| array::from_fn(|i| ray(i).o[a])),
            inv_near: array::from_fn(|a| array::from_fn(|i| inv[i][a] * sn)),
            inv_far: array::from_fn(|a| array::from_fn(|i| inv[i][a] * sf)),
            neg: array::from_fn(|a| array::from_fn(|i| inv[i][a] < 0.0)),
            t_min: array::from_fn(|i| ray(i).t_min),
        }
    }

    /// The children of `node` that the rays of `lanes` hit within `[t_min, t_best]`:
    /// `Slab::enter`'s arithmetic for each ray and child, `max`/`min` as SSE's
    /// `maxps`/`minps` (the bound when the distance is NaN).
    #[inline(always)]
    fn children(&self, node: &WideNode, lanes: u32, t_best: &[f32; PACKET], out: &mut Children<'_>) {
        let min: [&[f32; WIDTH]; 3] = array::from_fn(|a| bytemuck::cast_ref(&node.min[a]));
        let max: [&[f32; WIDTH]; 3] = array::from_fn(|a| bytemuck::cast_ref(&node.max[a]));
        for slot in 0..used_slots(node) {
            let (mut mask, mut lo) = (0, [0.0; PACKET]);
            for r in bits(lanes) {
                let (mut l, mut h) = (self.t_min[r], t_best[r]);
                for a in 0..3 {
                    let (near, far) =
                        if self.neg[a][r] { (max[a][slot], min[a][slot]) } else { (min[a][slot], max[a][slot]) };
                    let tn = (near - self.o[a][r]) * self.inv_near[a][r];
                    let tf = (far - self.o[a][r]) * self.inv_far[a][r];
                    l = if tn > l { tn } else { l };
                    h = if tf < h { tf } else { h };
                }
                lo[r] = l;
                mask |= u32::from(l <= h) << r;
            }
            if mask != 0 {
                push_child(out, node, slot, mask, lo);
            }
        }
    }
}
