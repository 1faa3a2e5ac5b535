//! Occlusion of a batch of rays in one traversal: a shading point's shadow rays
//! toward one light start at one point and fan out a little, so they visit nearly
//! the same nodes.
//!
//! Up to [`BATCH`] rays walk the tree together, each stack entry carrying the mask of
//! the rays that entered it. At a node every ray of the entry's mask that is not yet
//! occluded runs its own slab test (the single-ray kernels, `traverse.rs`), and each
//! hit child is pushed once with the rays that hit it; at a leaf each of those rays
//! runs its own triangle and sphere tests. A ray thus reaches exactly the leaves its
//! own traversal reaches and tests them alike, so the answers are
//! [`Bvh::any_hit`]'s, ray by ray; what is shared is each node's fetch and the stack.

use std::array;

#[cfg(target_arch = "x86_64")]
use super::Kernel;
#[cfg(target_arch = "x86_64")]
use super::avx2::{Slab8, Watertight8};
use super::intersect::{Watertight, Watertight4, sphere};
use super::node::{Block, LANES, WIDTH, WideNode};
use super::traverse::{STACK, Slab};
use super::{Bvh, leaf};
use crate::geom::Ray;

/// Rays per traversal: the bits of an entry's ray mask.
pub(super) const BATCH: usize = 16;

/// Stack entries: the child's index or first block, its primitive count (0 for
/// interior nodes), and the rays that entered it.
type Entry = (u32, u32, u32);

/// The stack kept on the thread's stack and zeroed per batch, as `traverse.rs` does
/// per ray; a batch that would overflow it starts over, its occluded rays kept, with
/// a [`STACK`]-long one.
const SHORT_STACK: usize = 64;

impl Bvh {
    /// [`Bvh::any_hit`] for each of `rays` into `occluded`, [`BATCH`] rays per traversal.
    pub(super) fn any_hit_batch(&self, rays: &[Ray], occluded: &mut [bool]) {
        assert_eq!(rays.len(), occluded.len(), "one answer slot per ray");
        for (rays, out) in rays.chunks(BATCH).zip(occluded.chunks_mut(BATCH)) {
            let valid = valid_mask(rays);
            let hit = if valid == 0 || self.primitives == 0 { 0 } else { self.any_hit_mask(rays, valid) };
            for (i, o) in out.iter_mut().enumerate() {
                *o = hit & (1 << i) != 0;
            }
        }
    }

    /// The occluded rays (a mask) among `active`, the valid ones of up to [`BATCH`]
    /// rays, in a non-empty tree.
    #[allow(unsafe_code)] // calling the AVX2 kernel, on a CPU that has it
    fn any_hit_mask(&self, rays: &[Ray], active: u32) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if self.kernel == Kernel::Avx2 {
            // SAFETY: `kernel` is only ever a supported one (`Kernel::detect`,
            // `Bvh::set_kernel`), and `Avx2` is supported when the CPU has AVX2 and FMA.
            return unsafe { self.any_hit_batch_avx2(rays, active) };
        }
        self.any_hit_batch_portable(rays, active)
    }

    /// [`Self::any_hit_mask`] with the portable kernels.
    fn any_hit_batch_portable(&self, rays: &[Ray], active: u32) -> u32 {
        let ray = |i: usize| &rays[i.min(rays.len() - 1)];
        let slabs: [Slab; BATCH] = array::from_fn(|i| Slab::new(ray(i)));
        let wt4: [Watertight4; BATCH] = array::from_fn(|i| Watertight4::new(&Watertight::new(ray(i).o, ray(i).d)));
        self.batch_with(
            rays,
            active,
            #[inline(always)]
            |r, node, t_max| slabs[r].enter(node, t_max).0,
            #[inline(always)]
            |r, triangles, t_min, t_max| triangles.iter().any(|b| wt4[r].block(b, t_min, t_max).mask != 0),
        )
    }

    /// [`Self::any_hit_batch_portable`] with the AVX2 kernels.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn any_hit_batch_avx2(&self, rays: &[Ray], active: u32) -> u32 {
        let ray = |i: usize| &rays[i.min(rays.len() - 1)];
        let slabs: [Slab8; BATCH] = array::from_fn(|i| Slab8::new(ray(i)));
        let wt8: [Watertight8; BATCH] = array::from_fn(|i| Watertight8::new(&Watertight::new(ray(i).o, ray(i).d)));
        self.batch_with(
            rays,
            active,
            #[inline(always)]
            |r, node, t_max| slabs[r].enter(node, t_max).0,
            #[inline(always)]
            |r, triangles, t_min, t_max| {
                triangles
                    .chunks(2)
                    .any(|pair| wt8[r].blocks::<2>(&pair[0], &pair[pair.len() - 1], t_min, t_max).mask != 0)
            },
        )
    }

    /// The traversal: `enter(ray, node, t_max)` is a ray's node test (its hit
    /// children's mask), `triangles(ray, blocks, t_min, t_max)` its leaf test.
    #[inline(always)]
    fn batch_with(
        &self,
        rays: &[Ray],
        mut active: u32,
        enter: impl Fn(usize, &WideNode, f32) -> u32,
        triangles: impl Fn(usize, &[Block], f32, f32) -> bool,
    ) -> u32 {
        let (nodes, blocks): (&[WideNode], &[Block]) = (&self.nodes, &self.blocks);
        if nodes.is_empty() {
            return 0;
        }
        let t_max: [f32; BATCH] = array::from_fn(|i| rays.get(i).map_or(0.0, |r| r.t_max.min(f32::MAX)));
        let mut occluded = 0;
        let mut short = [(0, 0, 0); SHORT_STACK];
        let mut long: Vec<Entry> = Vec::new();
        loop {
            let stack: &mut [Entry] = if long.is_empty() { &mut short } else { &mut long };
            let t = (&t_max, &enter, &triangles);
            if Self::batch_in(nodes, blocks, rays, t, stack, &mut active, &mut occluded) {
                return occluded;
            }
            long = vec![(0, 0, 0); STACK];
        }
    }

    /// [`Self::batch_with`] with `stack`: returns false, having stopped, when a node's
    /// hit children might not fit in it; the rays it found occluded are in `occluded`
    /// and out of `active`.
    #[inline(always)]
    fn batch_in<E, T>(
        nodes: &[WideNode],
        blocks: &[Block],
        rays: &[Ray],
        (t_max, enter, triangles): (&[f32; BATCH], &E, &T),
        stack: &mut [Entry],
        active: &mut u32,
        occluded: &mut u32,
    ) -> bool
    where
        E: Fn(usize, &WideNode, f32) -> u32,
        T: Fn(usize, &[Block], f32, f32) -> bool,
    {
        let mut sp = 0;
        let mut cur: Entry = (0, 0, *active);
        loop {
            let lanes = cur.2 & *active;
            if lanes != 0 && cur.1 > 0 {
                let (tn, sn) = leaf::parts(cur.1);
                let offset = cur.0 as usize;
                let (tris, spheres) = blocks[offset..offset + tn + sn].split_at(tn);
                for r in bits(lanes) {
                    let ray = &rays[r];
                    if triangles(r, tris, ray.t_min, t_max[r]) || spheres_hit(ray, spheres, t_max[r]) {
                        *occluded |= 1 << r;
                    }
                }
                *active &= !*occluded;
                if *active == 0 {
                    return true;
                }
            } else if lanes != 0 {
                if sp + WIDTH > stack.len() {
                    return false;
                }
                let node = &nodes[cur.0 as usize];
                let mut child = [0u32; WIDTH];
                for r in bits(lanes) {
                    for i in bits(enter(r, node, t_max[r])) {
                        child[i & (WIDTH - 1)] |= 1 << r;
                    }
                }
                let mut next = None;
                for (i, &mask) in child.iter().enumerate().filter(|(_, m)| **m != 0) {
                    let entry = (node.child[i], node.count[i], mask);
                    if next.is_none() {
                        next = Some(entry);
                    } else {
                        stack[sp] = entry;
                        sp += 1;
                    }
                }
                if let Some(entry) = next {
                    cur = entry;
                    continue;
                }
            }
            if sp == 0 {
                return true;
            }
            sp -= 1;
            cur = stack[sp];
        }
    }
}

/// The set bits of `mask`, lowest first.
#[inline(always)]
pub(super) fn bits(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            i
        })
    })
}

/// The valid rays of up to 32 `rays` (see [`Ray::is_valid`]), as a mask.
#[inline]
pub(super) fn valid_mask(rays: &[Ray]) -> u32 {
    rays.iter().enumerate().filter(|(_, r)| r.is_valid()).fold(0, |m, (i, _)| m | 1 << i)
}

/// `any_with`'s sphere test: whether `ray` hits any sphere of `spheres` within
/// `[t_min, t_max]`.
#[inline(always)]
fn spheres_hit(ray: &Ray, spheres: &[Block], t_max: f32) -> bool {
    let dd = ray.d.dot(ray.d);
    spheres.iter().any(|b| {
        (0..LANES).any(|lane| {
            let (center, radius) = b.sphere(lane);
            sphere(ray.o, ray.d, dd, center, radius, ray.t_min, t_max).is_some()
        })
    })
}
