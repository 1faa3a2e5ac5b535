//! Binned SAH construction (I. Wald, "On fast Construction of SAH-based Bounding
//! Volume Hierarchies", IEEE Symposium on Interactive Ray Tracing 2007).
//!
//! Every node bins its primitives' centroids on all three axes at once, sweeps the
//! bins for the cheapest surface-area-heuristic plane and partitions its slice of
//! the reference array in place, gathering the children's bounds and centroid
//! bounds on the way (so no extra pass). Subtrees above [`PARALLEL_THRESHOLD`]
//! references are built with `rayon::join`; the right one writes its nodes into
//! a vector of its own that is appended afterwards (one allocation per parallel
//! task, none per node). Nodes of at most [`SMALL`] references evaluate every
//! split exactly instead of binning. When all centroids coincide, or the tree
//! gets deep, nodes are split at the object median instead, which bounds the depth.

use glam::{Vec3, Vec3A};
use rayon::prelude::*;

use super::node::{BoxA, LANES, Node, NodePair, Ref};
use super::{BvhOptions, MAX_DEPTH};
use crate::geom::float::{next_float_down, next_float_up};
use crate::geom::{Aabb, Shape};

/// Most SAH bins per axis that [`super::BvhOptions::bins`] may ask for.
pub const MAX_BINS: usize = 32;

/// Subtrees with at least this many references build their halves in parallel.
pub(super) const PARALLEL_THRESHOLD: usize = 8 * 1024;

/// Nodes this deep split at the object median, not by the SAH. Median splits halve
/// the count, so at most 32 more levels follow: the tree stays under [`MAX_DEPTH`].
pub(super) const SAH_DEPTH_LIMIT: usize = MAX_DEPTH - 40;

impl BoxA {
    pub const EMPTY: BoxA = BoxA { min: Vec3A::INFINITY, max: Vec3A::NEG_INFINITY };

    #[inline(always)]
    pub fn union(self, o: BoxA) -> BoxA {
        BoxA { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    #[inline(always)]
    pub fn grow(self, p: Vec3A) -> BoxA {
        BoxA { min: self.min.min(p), max: self.max.max(p) }
    }

    /// Half the surface area; zero for an empty box.
    #[inline(always)]
    pub fn half_area(&self) -> f32 {
        let e = (self.max - self.min).max(Vec3A::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }

    fn extent(&self) -> [f32; 3] {
        (self.max - self.min).to_array()
    }

    pub fn aabb(&self) -> Aabb {
        Aabb { min: self.min.into(), max: self.max.into() }
    }
}

impl Ref {
    const ZERO: Ref =
        Ref { bounds: BoxA { min: Vec3A::ZERO, max: Vec3A::ZERO }, geom_id: 0, prim_id: 0, sphere: false };

    fn new(min: Vec3, max: Vec3, geom_id: u32, prim_id: u32, sphere: bool) -> Self {
        Ref { bounds: BoxA { min: min.into(), max: max.into() }, geom_id, prim_id, sphere }
    }

    #[inline(always)]
    fn bounds(&self) -> BoxA {
        self.bounds
    }

    /// Centroid of the bounds (halves first, so huge coordinates do not overflow).
    #[inline(always)]
    pub fn centroid(&self) -> Vec3A {
        self.bounds.min * 0.5 + self.bounds.max * 0.5
    }
}

/// The bounds of a sphere, rounded outwards.
#[must_use]
pub(super) fn sphere_bounds(center: Vec3, radius: f32) -> Aabb {
    let lo = center - Vec3::splat(radius);
    let hi = center + Vec3::splat(radius);
    Aabb { min: lo.to_array().map(next_float_down).into(), max: hi.to_array().map(next_float_up).into() }
}

/// References to every valid primitive of `shapes`, in shape order.
pub(super) fn collect_refs(shapes: &[Shape]) -> Vec<Ref> {
    let mut refs = Vec::new();
    for (g, shape) in shapes.iter().enumerate() {
        let Ok(geom_id) = u32::try_from(g) else { break };
        let n = shape.len().min(u32::MAX as usize);
        match shape {
            Shape::Triangles(mesh) => refs.par_extend((0..n).into_par_iter().filter_map(|i| {
                if !mesh.is_valid_triangle(i) {
                    return None;
                }
                let [a, b, c] = mesh.triangle(i)?;
                Some(Ref::new(a.min(b).min(c), a.max(b).max(c), geom_id, i as u32, false))
            })),
            Shape::Spheres(spheres) => refs.par_extend(spheres[..n].par_iter().enumerate().filter_map(|(i, s)| {
                let b = sphere_bounds(s.center, s.radius);
                (s.is_valid() && b.min.is_finite() && b.max.is_finite())
                    .then_some(Ref::new(b.min, b.max, geom_id, i as u32, true))
            })),
        }
    }
    refs
}

/// A built tree, before the primitives are packed.
pub(super) struct Tree {
    pub root: Node,
    pub pairs: Vec<NodePair>,
    pub depth: usize,
}

/// Bounds and centroid bounds of a set of references.
#[derive(Clone, Copy, Debug)]
pub(super) struct Extent {
    pub bounds: BoxA,
    pub centroids: BoxA,
}

impl Extent {
    pub const EMPTY: Extent = Extent { bounds: BoxA::EMPTY, centroids: BoxA::EMPTY };

    #[inline(always)]
    pub fn add(&mut self, r: &Ref) {
        self.bounds = self.bounds.union(r.bounds());
        self.centroids = self.centroids.grow(r.centroid());
    }

    pub fn union(self, o: Extent) -> Extent {
        Extent { bounds: self.bounds.union(o.bounds), centroids: self.centroids.union(o.centroids) }
    }

    pub fn of(refs: &[Ref]) -> Extent {
        let mut e = Extent::EMPTY;
        refs.iter().for_each(|r| e.add(r));
        e
    }
}

/// The SAH constants and limits, validated.
pub(super) struct Ctx {
    pub bins: usize,
    pub max_leaf: usize,
    pub traversal_cost: f32,
}

impl Ctx {
    pub fn new(options: &BvhOptions) -> Self {
        Ctx {
            bins: options.bins.clamp(2, MAX_BINS),
            max_leaf: options.max_leaf_size.max(1),
            traversal_cost: options.traversal_cost,
        }
    }
}

/// Builds the tree over `refs`, reordering them into leaf order.
pub(super) fn build_tree(refs: &mut [Ref], options: &BvhOptions) -> Tree {
    if refs.is_empty() {
        return Tree { root: Node::EMPTY, pairs: Vec::new(), depth: 0 };
    }
    let ctx = Ctx::new(options);
    let ext = if refs.len() >= PARALLEL_THRESHOLD {
        refs.par_chunks(4096).map(Extent::of).reduce(|| Extent::EMPTY, Extent::union)
    } else {
        Extent::of(refs)
    };
    let mut pairs = Vec::with_capacity(refs.len() / 2);
    let (root, depth) = build_node(&ctx, refs, 0, ext, 0, &mut pairs);
    pairs.shrink_to_fit();
    Tree { root, pairs, depth }
}

/// Builds the subtree over `refs` (which start at `first` in the whole array),
/// appending its descendants to `out` in pairs. Returns the subtree's root node
/// and the depth of its deepest leaf.
pub(super) fn build_node(
    ctx: &Ctx,
    refs: &mut [Ref],
    first: usize,
    ext: Extent,
    depth: usize,
    out: &mut Vec<NodePair>,
) -> (Node, usize) {
    let n = refs.len();
    let leaf = Node::new(ext.bounds.aabb(), first as u32, n as u32);
    if n == 1 {
        return (leaf, depth);
    }
    let split = if depth >= SAH_DEPTH_LIMIT {
        None
    } else if n <= SMALL {
        find_split_small(ctx, refs, &ext)
    } else {
        find_split(ctx, refs, &ext)
    };
    let (mid, left, right) = match split {
        Some(s) if n <= ctx.max_leaf && blocks(n) <= s.cost => return (leaf, depth),
        Some(s) if n <= SMALL => {
            sort_small(refs, s.axis);
            (s.pos, Extent::of(&refs[..s.pos]), Extent::of(&refs[s.pos..]))
        }
        Some(s) => partition(refs, &ext, ctx.bins, &s),
        None if n <= ctx.max_leaf => return (leaf, depth),
        None => median_split(refs, &ext),
    };
    let p = out.len();
    out.push(NodePair::new([Node::EMPTY; 2]));
    let (lrefs, rrefs) = refs.split_at_mut(mid);
    let ((l, ld), (r, rd)) = if n >= PARALLEL_THRESHOLD {
        let (l, (r, sub)) = rayon::join(
            || build_node(ctx, lrefs, first, left, depth + 1, out),
            || {
                let mut sub = Vec::with_capacity(rrefs.len() / 2);
                let r = build_node(ctx, rrefs, first + mid, right, depth + 1, &mut sub);
                (r, sub)
            },
        );
        let base = out.len() as u32;
        out.extend(sub.into_iter().map(|mut pair| {
            for (offset, &count) in pair.offset.iter_mut().zip(&pair.count) {
                if count == 0 {
                    *offset += base;
                }
            }
            pair
        }));
        (l, (relocate(r.0, base), r.1))
    } else {
        let l = build_node(ctx, lrefs, first, left, depth + 1, out);
        let r = build_node(ctx, rrefs, first + mid, right, depth + 1, out);
        (l, r)
    };
    out[p] = NodePair::new([l, r]);
    (Node::new(ext.bounds.aabb(), p as u32, 0), ld.max(rd))
}

/// The SAH cost of testing `n` primitives: the blocks of [`LANES`] they fill, as
/// one block test costs about what one primitive test would.
#[inline(always)]
pub(super) fn blocks(n: usize) -> f32 {
    n.div_ceil(LANES) as f32
}

/// `node` with its child-pair index moved by `base` (leaves unchanged).
#[inline]
pub(super) fn relocate(node: Node, base: u32) -> Node {
    if node.is_leaf() { node } else { Node { offset: node.offset + base, ..node } }
}

/// Nodes of at most this many references evaluate the SAH exactly (every split
/// between centroids sorted along each axis) instead of binning: cheaper for small
/// nodes, which are most of them, and better.
pub(super) const SMALL: usize = 16;

/// The cheapest exact SAH split of at most [`SMALL`] references: `pos` counts the
/// references going left once sorted by centroid along `axis` (see [`sort_small`]).
fn find_split_small(ctx: &Ctx, refs: &[Ref], ext: &Extent) -> Option<Split> {
    let n = refs.len();
    debug_assert!((2..=SMALL).contains(&n));
    let extent = ext.centroids.extent();
    let inv_area = 1.0 / ext.bounds.half_area().max(f32::MIN_POSITIVE);
    let mut best: Option<Split> = None;
    for (axis, &e) in extent.iter().enumerate() {
        if e.is_nan() || e <= 0.0 {
            continue;
        }
        let order = sorted_order(refs, axis);
        let mut right_area = [0.0f32; SMALL];
        let mut acc = BoxA::EMPTY;
        for i in (1..n).rev() {
            acc = acc.union(refs[usize::from(order[i])].bounds());
            right_area[i] = acc.half_area();
        }
        let mut acc = BoxA::EMPTY;
        for i in 1..n {
            acc = acc.union(refs[usize::from(order[i - 1])].bounds());
            let cost = ctx.traversal_cost + (acc.half_area() * blocks(i) + right_area[i] * blocks(n - i)) * inv_area;
            if best.is_none_or(|b| cost < b.cost) {
                best = Some(Split { axis, pos: i, cost });
            }
        }
    }
    best
}

/// The indices of at most [`SMALL`] references in order of their centroid along
/// `axis`, ties in index order (a stable insertion sort on precomputed keys).
fn sorted_order(refs: &[Ref], axis: usize) -> [u8; SMALL] {
    let mut keys = [(0.0f32, 0u8); SMALL];
    let n = refs.len();
    for (i, r) in refs.iter().enumerate() {
        keys[i] = (r.centroid()[axis], i as u8);
        let mut j = i;
        while j > 0 && keys[j - 1].0 > keys[j].0 {
            keys.swap(j - 1, j);
            j -= 1;
        }
    }
    let mut order = [0u8; SMALL];
    for (o, k) in order[..n].iter_mut().zip(&keys) {
        *o = k.1;
    }
    order
}

/// Sorts at most [`SMALL`] references into the order [`sorted_order`] gives, so
/// that [`find_split_small`] and the final partition agree even on equal centroids.
fn sort_small(refs: &mut [Ref], axis: usize) {
    let order = sorted_order(refs, axis);
    let mut copy = [Ref::ZERO; SMALL];
    copy[..refs.len()].copy_from_slice(refs);
    for (r, &i) in refs.iter_mut().zip(&order) {
        *r = copy[usize::from(i)];
    }
}

/// A chosen SAH split: the references whose centroid falls in bins `< pos` of `axis` go left.
#[derive(Clone, Copy, Debug)]
pub(super) struct Split {
    pub axis: usize,
    pub pos: usize,
    /// SAH cost of the split relative to the node's area, in primitive tests.
    pub cost: f32,
}

/// Maps centroids to bins over the centroid bounds.
pub(super) struct Binner {
    min: [f32; 3],
    scale: [f32; 3],
    last: usize,
}

impl Binner {
    pub fn new(centroids: &BoxA, bins: usize) -> Self {
        let scale = centroids.extent().map(|e| if e > 0.0 && e.is_finite() { bins as f32 / e } else { 0.0 });
        let m = centroids.min;
        Binner { min: [m.x, m.y, m.z], scale, last: bins - 1 }
    }

    /// The bin of `c` on `axis`. The cast saturates (NaN to 0), so any input gives a
    /// bin in range; the same function serves binning and partitioning, so both agree.
    #[inline]
    pub fn bin(&self, c: f32, axis: usize) -> usize {
        (((c - self.min[axis]) * self.scale[axis]) as usize).min(self.last)
    }
}

#[derive(Clone, Copy, Debug)]
struct Bin {
    bounds: BoxA,
    count: u32,
}

impl Bin {
    const EMPTY: Bin = Bin { bounds: BoxA::EMPTY, count: 0 };
}

/// The cheapest SAH split of `refs` over all three axes, or `None` when the
/// centroids coincide (no plane separates them).
#[inline(never)]
pub(super) fn find_split(ctx: &Ctx, refs: &[Ref], ext: &Extent) -> Option<Split> {
    let nb = ctx.bins;
    let binner = Binner::new(&ext.centroids, nb);
    if binner.scale == [0.0; 3] {
        return None;
    }
    let mut bins = [[Bin::EMPTY; MAX_BINS]; 3];
    for r in refs {
        let c = r.centroid().to_array();
        for (axis, axis_bins) in bins.iter_mut().enumerate() {
            let b = &mut axis_bins[binner.bin(c[axis], axis)];
            b.count += 1;
            b.bounds = b.bounds.union(r.bounds());
        }
    }
    let inv_area = 1.0 / ext.bounds.half_area().max(f32::MIN_POSITIVE);
    let mut best: Option<Split> = None;
    for (axis, axis_bins) in bins.iter().enumerate() {
        if binner.scale[axis] == 0.0 {
            continue;
        }
        let axis_bins = &axis_bins[..nb];
        // right_cost[i]: area × count of bins i.. ; right_count[i]: their count.
        let mut right_cost = [0.0f32; MAX_BINS];
        let mut right_count = [0u32; MAX_BINS];
        let mut acc = Bin::EMPTY;
        for i in (1..nb).rev() {
            acc.bounds = acc.bounds.union(axis_bins[i].bounds);
            acc.count += axis_bins[i].count;
            right_cost[i] = acc.bounds.half_area() * blocks(acc.count as usize);
            right_count[i] = acc.count;
        }
        let mut acc = Bin::EMPTY;
        for i in 1..nb {
            acc.bounds = acc.bounds.union(axis_bins[i - 1].bounds);
            acc.count += axis_bins[i - 1].count;
            if acc.count == 0 || right_count[i] == 0 {
                continue;
            }
            let cost =
                ctx.traversal_cost + (acc.bounds.half_area() * blocks(acc.count as usize) + right_cost[i]) * inv_area;
            if best.is_none_or(|b| cost < b.cost) {
                best = Some(Split { axis, pos: i, cost });
            }
        }
    }
    best
}

/// Partitions `refs` in place by `split`; returns the count going left and both sides' extents.
pub(super) fn partition(refs: &mut [Ref], ext: &Extent, bins: usize, split: &Split) -> (usize, Extent, Extent) {
    let binner = Binner::new(&ext.centroids, bins);
    let (mut l, mut r) = (0, refs.len());
    let (mut left, mut right) = (Extent::EMPTY, Extent::EMPTY);
    while l < r {
        let x = refs[l];
        if binner.bin(x.centroid()[split.axis], split.axis) < split.pos {
            left.add(&x);
            l += 1;
        } else {
            right.add(&x);
            r -= 1;
            refs.swap(l, r);
        }
    }
    if l == 0 || l == refs.len() {
        // Cannot happen (binning counted both sides non-empty); stay safe anyway.
        return median_split(refs, ext);
    }
    (l, left, right)
}

/// Splits `refs` at the object median along the widest centroid axis.
pub(super) fn median_split(refs: &mut [Ref], ext: &Extent) -> (usize, Extent, Extent) {
    let e = ext.centroids.extent();
    let axis = if e[0] >= e[1] && e[0] >= e[2] {
        0
    } else if e[1] >= e[2] {
        1
    } else {
        2
    };
    let mid = refs.len() / 2;
    refs.select_nth_unstable_by(mid, |a, b| a.centroid()[axis].total_cmp(&b.centroid()[axis]));
    (mid, Extent::of(&refs[..mid]), Extent::of(&refs[mid..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// References for spheres at x = 2⁻ⁱ: the SAH would peel them off one level at a time.
    fn exponential_refs(n: i32) -> Vec<Ref> {
        (0..n)
            .map(|i| {
                let b = sphere_bounds(Vec3::new(0.5f32.powi(i), 0.0, 0.0), 0.5f32.powi(i + 2));
                Ref::new(b.min, b.max, 0, i as u32, true)
            })
            .collect()
    }

    #[test]
    fn median_splits_below_the_depth_limit_are_balanced() {
        let mut refs = exponential_refs(100);
        let ctx = Ctx { bins: 2, max_leaf: 1, traversal_cost: 1.0 };
        let ext = Extent::of(&refs);
        let mut pairs = Vec::new();
        let (root, depth) = build_node(&ctx, &mut refs, 0, ext, SAH_DEPTH_LIMIT, &mut pairs);
        // 100 references in leaves of one: exactly ⌈log₂ 100⌉ = 7 median levels.
        assert_eq!(depth - SAH_DEPTH_LIMIT, 7);
        assert_eq!((root.count, pairs.len()), (0, 99));
        // Above the limit the same input goes much deeper.
        let mut refs = exponential_refs(100);
        let (_, depth) = build_node(&ctx, &mut refs, 0, ext, 0, &mut Vec::new());
        assert!(depth > 30, "depth {depth}");
    }

    #[test]
    fn binning_and_partition_agree() {
        // Whatever the split, the partition puts exactly the binned counts on each side.
        let mut refs: Vec<Ref> = (0..1000)
            .map(|i| {
                let x = ((i * 7919) % 1000) as f32 * 0.001;
                let p = Vec3::new(x, (x * 13.0).fract(), (x * 29.0).fract());
                Ref::new(p, p + Vec3::splat(0.01), 0, i, false)
            })
            .collect();
        let ext = Extent::of(&refs);
        let ctx = Ctx { bins: 16, max_leaf: 4, traversal_cost: 1.0 };
        let split = find_split(&ctx, &refs, &ext).expect("a split");
        let binner = Binner::new(&ext.centroids, ctx.bins);
        let left = refs.iter().filter(|r| binner.bin(r.centroid()[split.axis], split.axis) < split.pos).count();
        let (mid, l, r) = partition(&mut refs, &ext, ctx.bins, &split);
        assert_eq!(mid, left);
        assert_eq!(l.bounds.union(r.bounds), ext.bounds);
        assert!(refs[..mid].iter().all(|x| binner.bin(x.centroid()[split.axis], split.axis) < split.pos));
        assert!(refs[mid..].iter().all(|x| binner.bin(x.centroid()[split.axis], split.axis) >= split.pos));
    }
}
