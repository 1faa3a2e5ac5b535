//! Spatial splits (M. Stich, H. Friedrich, A. Dietrich, "Spatial Splits in
//! Bounding Volume Hierarchies", High Performance Graphics 2009).
//!
//! Where the best object split leaves children whose boxes overlap by more than
//! `α` times the root's area, the node also bins its references spatially: each
//! reference is clipped to every bin it spans (a triangle's part in the slab, a
//! sphere's box cut by the slab), entries and exits are counted per bin and the
//! planes swept for the cheapest SAH. A spatial split sends references on one side
//! of the plane to that side and clips the straddling ones into both, unless
//! "unsplitting" (keeping one whole on one side) is cheaper. Each subtree gets a
//! share of the duplication budget proportional to its references, so the build is
//! deterministic and the references stay under `1 + duplication` times the
//! primitives. Below [`SPATIAL_MIN`] references, or with no budget left, nodes
//! are built in place by [`super::builder::build_node`].
//!
//! A primitive may so be referenced by several leaves, but by each at most once:
//! [`super::leaf::pack`] merges the pieces of one primitive that end in one leaf.
//! A clipped box holds the exact box of the triangle's part in the slab, widened
//! by the rounding error of the edge/plane intersections, so every point of a
//! triangle lies in some leaf's box and in all its ancestors'.

use glam::Vec3A;
use rayon::prelude::*;

use super::builder::{
    Ctx, Extent, MAX_BINS, PARALLEL_THRESHOLD, SAH_DEPTH_LIMIT, Tree, blocks, build_node, find_split, median_split,
    partition, relocate,
};
use super::node::{BoxA, Node, NodePair, Ref};
use crate::geom::Shape;

/// Settings of spatial splits, see [`super::Bvh::build_spatial`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialSplits {
    /// A node tries spatial splits when its object split's children's boxes
    /// overlap by more than this fraction of the root's surface area.
    pub alpha: f32,
    /// Most extra references, as a fraction of the primitives (0 disables spatial splits).
    pub duplication: f32,
    /// Spatial bins per axis (clamped to `2..=`[`MAX_BINS`]).
    pub bins: usize,
}

impl SpatialSplits {
    /// No spatial splits: the plain binned SAH build.
    pub const OFF: SpatialSplits = SpatialSplits { alpha: f32::INFINITY, duplication: 0.0, bins: 16 };

    /// The usual `α = 10⁻⁵`, at most 30% more references and 16 spatial bins (on
    /// the dragon 32 bins build slower and trace no faster, 10⁻⁴ is no better).
    pub const ON: SpatialSplits = SpatialSplits { alpha: 1e-5, duplication: 0.3, bins: 16 };

    /// True when these settings can split anything.
    #[must_use]
    pub fn enabled(&self) -> bool {
        self.duplication > 0.0 && self.alpha.is_finite()
    }
}

/// Nodes with fewer references are built in place without spatial splits.
const SPATIAL_MIN: usize = 256;

struct SCtx<'a> {
    ctx: &'a Ctx,
    shapes: &'a [Shape],
    /// `α` times the root's half area.
    min_overlap: f32,
    /// Spatial bins per axis.
    bins: usize,
}

/// Builds the tree over `refs` with spatial splits; returns it and the references
/// in leaf order (possibly more than given, see the module docs).
pub(super) fn build_tree(refs: Vec<Ref>, ctx: &Ctx, shapes: &[Shape], spatial: &SpatialSplits) -> (Tree, Vec<Ref>) {
    if refs.is_empty() {
        return (Tree { root: Node::EMPTY, pairs: Vec::new(), depth: 0 }, refs);
    }
    let ext = if refs.len() >= PARALLEL_THRESHOLD {
        refs.par_chunks(4096).map(Extent::of).reduce(|| Extent::EMPTY, Extent::union)
    } else {
        Extent::of(&refs)
    };
    let alpha = if spatial.alpha.is_nan() { f32::INFINITY } else { spatial.alpha.max(0.0) };
    let s = SCtx { ctx, shapes, min_overlap: alpha * ext.bounds.half_area(), bins: spatial.bins.clamp(2, MAX_BINS) };
    let budget = if spatial.duplication > 0.0 {
        (f64::from(spatial.duplication.min(4.0)) * refs.len() as f64) as usize
    } else {
        0
    };
    let mut pairs = Vec::with_capacity(refs.len() / 2);
    let mut out = Vec::with_capacity(refs.len() + budget / 2);
    let (root, depth) = node(&s, refs, ext, 0, budget, &mut pairs, &mut out);
    pairs.shrink_to_fit();
    (Tree { root, pairs, depth }, out)
}

/// Builds the subtree over `refs`, appending its node pairs to `pairs` and its
/// leaves' references to `out` (leaf offsets index `out`).
fn node(
    s: &SCtx,
    mut refs: Vec<Ref>,
    ext: Extent,
    depth: usize,
    budget: usize,
    pairs: &mut Vec<NodePair>,
    out: &mut Vec<Ref>,
) -> (Node, usize) {
    let n = refs.len();
    if n < SPATIAL_MIN || budget == 0 || depth >= SAH_DEPTH_LIMIT {
        let first = out.len();
        out.extend_from_slice(&refs);
        drop(refs);
        return build_node(s.ctx, &mut out[first..], first, ext, depth, pairs);
    }
    let object = find_split(s.ctx, &refs, &ext);
    let try_spatial = object.as_ref().is_none_or(|o| overlap(s, &refs, &ext, o) > s.min_overlap);
    let spatial = if try_spatial { find_spatial(s, &refs, &ext, budget) } else { None }
        .filter(|sp| object.as_ref().is_none_or(|o| sp.cost < o.cost));
    let best = spatial.as_ref().map(|sp| sp.cost).or(object.as_ref().map(|o| o.cost));
    if n <= s.ctx.max_leaf && best.is_none_or(|c| blocks(n) <= c) {
        let first = out.len();
        out.extend_from_slice(&refs);
        return (Node::new(ext.bounds.aabb(), first as u32, n as u32), depth);
    }
    let split = spatial.and_then(|sp| split_spatial(s, &refs, &sp));
    let (left, right, le, re) = match split {
        Some((l, r)) => {
            let (le, re) = (Extent::of(&l), Extent::of(&r));
            (l, r, le, re)
        }
        None => {
            let (mid, le, re) = match &object {
                Some(o) => partition(&mut refs, &ext, s.ctx.bins, o),
                None => median_split(&mut refs, &ext),
            };
            let right = refs.split_off(mid);
            (refs, right, le, re)
        }
    };
    let (nl, nr) = (left.len(), right.len());
    let remaining = budget.saturating_sub(nl + nr - n);
    let lb = (remaining as u128 * nl as u128 / (nl + nr) as u128) as usize;
    let rb = remaining - lb;
    let p = pairs.len();
    pairs.push(NodePair::new([Node::EMPTY; 2]));
    let ((l, ld), (r, rd)) = if n >= PARALLEL_THRESHOLD {
        let (l, (r, sub, sub_out)) = rayon::join(
            || node(s, left, le, depth + 1, lb, pairs, out),
            || {
                let (mut sub, mut sub_out) = (Vec::new(), Vec::new());
                let r = node(s, right, re, depth + 1, rb, &mut sub, &mut sub_out);
                (r, sub, sub_out)
            },
        );
        let base = pairs.len() as u32;
        let ref_base = out.len() as u32;
        pairs.extend(sub.into_iter().map(|mut pair| {
            for (offset, &count) in pair.offset.iter_mut().zip(&pair.count) {
                *offset += if count == 0 { base } else { ref_base };
            }
            pair
        }));
        out.extend(sub_out);
        let r0 = if r.0.is_leaf() { Node { offset: r.0.offset + ref_base, ..r.0 } } else { relocate(r.0, base) };
        (l, (r0, r.1))
    } else {
        let l = node(s, left, le, depth + 1, lb, pairs, out);
        let r = node(s, right, re, depth + 1, rb, pairs, out);
        (l, r)
    };
    pairs[p] = NodePair::new([l, r]);
    (Node::new(ext.bounds.aabb(), p as u32, 0), ld.max(rd))
}

/// Intersection of two boxes (empty when they do not meet).
fn intersection(a: BoxA, b: BoxA) -> BoxA {
    BoxA { min: a.min.max(b.min), max: a.max.min(b.max) }
}

fn is_empty(b: &BoxA) -> bool {
    b.min.cmpgt(b.max).any()
}

/// Half area of the overlap of the boxes of the object split's two children.
fn overlap(s: &SCtx, refs: &[Ref], ext: &Extent, split: &super::builder::Split) -> f32 {
    let binner = super::builder::Binner::new(&ext.centroids, s.ctx.bins);
    let side = |chunk: &[Ref]| {
        let (mut l, mut r) = (BoxA::EMPTY, BoxA::EMPTY);
        for x in chunk {
            if binner.bin(x.centroid()[split.axis], split.axis) < split.pos {
                l = l.union(x.bounds);
            } else {
                r = r.union(x.bounds);
            }
        }
        (l, r)
    };
    let (l, r) = if refs.len() >= PARALLEL_THRESHOLD {
        refs.par_chunks(4096).map(side).reduce(|| (BoxA::EMPTY, BoxA::EMPTY), |a, b| (a.0.union(b.0), a.1.union(b.1)))
    } else {
        side(refs)
    };
    let o = intersection(l, r);
    if is_empty(&o) { 0.0 } else { o.half_area() }
}

/// The vertices of `r`'s triangle (`None` for a sphere).
fn vertices(shapes: &[Shape], r: &Ref) -> Option<[Vec3A; 3]> {
    match &shapes[r.geom_id as usize] {
        Shape::Triangles(mesh) if !r.sphere => mesh.triangle(r.prim_id as usize).map(|t| t.map(Vec3A::from)),
        _ => None,
    }
}

/// The box of the part of `r`'s primitive between `lo` and `hi` on `axis`, within
/// `r`'s box (empty when there is none); `v` is the triangle ([`vertices`]) or
/// `None` for a sphere, whose box is cut instead.
pub(super) fn clip(r: &Ref, v: Option<&[Vec3A; 3]>, axis: usize, lo: f32, hi: f32) -> BoxA {
    let mut slab = r.bounds;
    slab.min[axis] = slab.min[axis].max(lo);
    slab.max[axis] = slab.max[axis].min(hi);
    let Some(v) = v else {
        return if is_empty(&slab) { BoxA::EMPTY } else { slab };
    };
    let mut b = BoxA::EMPTY;
    for i in 0..3 {
        let (p, q) = (v[i], v[(i + 1) % 3]);
        if lo <= p[axis] && p[axis] <= hi {
            b = b.grow(p);
        }
        for plane in [lo, hi] {
            if (p[axis] < plane && plane < q[axis]) || (q[axis] < plane && plane < p[axis]) {
                let (xl, xh) = edge_point(p, q, axis, plane);
                b = b.grow(xl).grow(xh);
            }
        }
    }
    let b = intersection(b, slab);
    if is_empty(&b) { BoxA::EMPTY } else { b }
}

/// Where the edge `p`–`q` crosses `plane` on `axis`: two corners of a box that
/// holds the true point (the rounding error of the computed one is far below the
/// widening, and the true point lies within the edge's box).
#[inline]
fn edge_point(p: Vec3A, q: Vec3A, axis: usize, plane: f32) -> (Vec3A, Vec3A) {
    let t = (plane - p[axis]) / (q[axis] - p[axis]);
    let x = p + (q - p) * t;
    let err = (p.abs() + q.abs()) * (4.0 * f32::EPSILON);
    let (mut xl, mut xh) = ((x - err).max(p.min(q)), (x + err).min(p.max(q)));
    xl[axis] = plane;
    xh[axis] = plane;
    (xl, xh)
}

/// A spatial split: the plane on `axis`, its SAH cost, and the sweep's estimate
/// of the two sides (their boxes and reference counts), for unsplitting.
#[derive(Clone, Copy, Debug)]
struct SpatialSplit {
    axis: usize,
    plane: f32,
    cost: f32,
    left: BoxA,
    right: BoxA,
    left_count: usize,
    right_count: usize,
}

#[derive(Clone, Copy)]
struct SBin {
    bounds: BoxA,
    entry: u32,
    exit: u32,
}

const SBIN_EMPTY: SBin = SBin { bounds: BoxA::EMPTY, entry: 0, exit: 0 };

type SBins = [[SBin; MAX_BINS]; 3];

/// The spatial bins of a node: `nb` equal slabs of its extent per axis, on the axes
/// where the extent is neither flat nor infinite (`ok`).
struct Grid {
    nb: usize,
    lo: [f32; 3],
    extent: [f32; 3],
    ok: [bool; 3],
    scale: [f32; 3],
}

impl Grid {
    fn new(nb: usize, ext: &Extent) -> Grid {
        let extent = (ext.bounds.max - ext.bounds.min).to_array();
        Grid {
            nb,
            lo: ext.bounds.min.to_array(),
            extent,
            ok: extent.map(|e| e > 0.0 && e.is_finite()),
            scale: extent.map(|e| nb as f32 / e),
        }
    }

    /// The plane on `axis` below bin `i` (`nb`: the extent's upper side).
    fn plane(&self, axis: usize, i: usize) -> f32 {
        self.lo[axis] + self.extent[axis] * (i as f32 / self.nb as f32)
    }

    /// The bin of coordinate `c` on `axis`.
    fn bin(&self, axis: usize, c: f32) -> usize {
        (((c - self.lo[axis]) * self.scale[axis]) as usize).min(self.nb - 1)
    }
}

/// Per axis the bins, and the scratch boxes of one triangle's parts per bin (boxed:
/// too large for the stacks of rayon's folds).
type Binned = Box<(SBins, [BoxA; MAX_BINS])>;

fn no_bins() -> Binned {
    Box::new(([[SBIN_EMPTY; MAX_BINS]; 3], [BoxA::EMPTY; MAX_BINS]))
}

/// The cheapest spatial split that duplicates at most `budget` references.
fn find_spatial(s: &SCtx, refs: &[Ref], ext: &Extent, budget: usize) -> Option<SpatialSplit> {
    let grid = Grid::new(s.bins, ext);
    let fill = |acc: Binned, r: &Ref| bin_reference(s, &grid, acc, r);
    let bins = if refs.len() >= PARALLEL_THRESHOLD {
        refs.par_chunks(4096).map(|c| c.iter().fold(no_bins(), fill)).reduce(no_bins, merge_bins)
    } else {
        refs.iter().fold(no_bins(), fill)
    };
    let inv_area = 1.0 / ext.bounds.half_area().max(f32::MIN_POSITIVE);
    let mut best: Option<SpatialSplit> = None;
    for (axis, axis_bins) in bins.0.iter().enumerate().filter(|&(a, _)| grid.ok[a]) {
        let sweep = Sweep { grid: &grid, axis, max_refs: refs.len() + budget, inv_area };
        sweep.best_plane(s, &axis_bins[..grid.nb], &mut best);
    }
    best
}

/// Bins one reference on every axis: an entry in its first bin, an exit in its last,
/// and its part in each bin it spans grown into that bin's box.
fn bin_reference(s: &SCtx, grid: &Grid, mut acc: Binned, r: &Ref) -> Binned {
    let (bins, parts) = &mut *acc;
    let span = [0, 1, 2].map(|axis| {
        if grid.ok[axis] { (grid.bin(axis, r.bounds.min[axis]), grid.bin(axis, r.bounds.max[axis])) } else { (0, 0) }
    });
    let v = if span.iter().any(|&(b0, b1)| b0 != b1) { vertices(s.shapes, r) } else { None };
    for axis in (0..3).filter(|&a| grid.ok[a]) {
        let (b0, b1) = span[axis];
        let axis_bins = &mut bins[axis];
        axis_bins[b0].entry += 1;
        axis_bins[b1].exit += 1;
        if b0 == b1 {
            axis_bins[b0].bounds = axis_bins[b0].bounds.union(r.bounds);
        } else if let Some(v) = &v {
            bin_triangle_parts(grid, axis, r, v, (b0, b1), axis_bins, parts);
        } else {
            for (b, sb) in axis_bins.iter_mut().enumerate().take(b1 + 1).skip(b0) {
                sb.bounds = sb.bounds.union(clip(r, None, axis, grid.plane(axis, b), grid.plane(axis, b + 1)));
            }
        }
    }
    acc
}

/// Grows the bins `b0..=b1` on `axis` by the parts of triangle `v` (reference `r`)
/// in their slabs: its vertices and its edges' crossings of the planes between, each
/// in the bins it bounds, then cut to the slabs. `parts` is left empty.
fn bin_triangle_parts(
    grid: &Grid,
    axis: usize,
    r: &Ref,
    v: &[Vec3A; 3],
    (b0, b1): (usize, usize),
    axis_bins: &mut [SBin; MAX_BINS],
    parts: &mut [BoxA; MAX_BINS],
) {
    let vb = v.map(|p| grid.bin(axis, p[axis]).clamp(b0, b1));
    for (p, &b) in v.iter().zip(&vb) {
        parts[b] = parts[b].grow(*p);
    }
    for i in 0..3 {
        let (j, k) = (i, (i + 1) % 3);
        let (p, q) = (v[j], v[k]);
        for c in vb[j].min(vb[k]) + 1..=vb[j].max(vb[k]) {
            let pl = grid.plane(axis, c);
            if (p[axis] < pl && pl < q[axis]) || (q[axis] < pl && pl < p[axis]) {
                let x = edge_point(p, q, axis, pl);
                parts[c - 1] = parts[c - 1].grow(x.0).grow(x.1);
                parts[c] = parts[c].grow(x.0).grow(x.1);
            }
        }
    }
    for (b, sb) in axis_bins.iter_mut().enumerate().take(b1 + 1).skip(b0) {
        let mut slab = r.bounds;
        slab.min[axis] = slab.min[axis].max(grid.plane(axis, b));
        slab.max[axis] = slab.max[axis].min(grid.plane(axis, b + 1));
        let part = intersection(std::mem::replace(&mut parts[b], BoxA::EMPTY), slab);
        if !is_empty(&part) {
            sb.bounds = sb.bounds.union(part);
        }
    }
}

/// Two halves' bins as one: boxes united, entries and exits added.
fn merge_bins(mut a: Binned, b: Binned) -> Binned {
    for (x, y) in a.0.iter_mut().flatten().zip(b.0.iter().flatten()) {
        x.bounds = x.bounds.union(y.bounds);
        x.entry += y.entry;
        x.exit += y.exit;
    }
    a
}

/// The SAH sweep over one axis's spatial bins.
struct Sweep<'a> {
    grid: &'a Grid,
    axis: usize,
    /// Most references both sides may hold together (the node's plus the budget).
    max_refs: usize,
    /// 1 / the node's half area.
    inv_area: f32,
}

impl Sweep<'_> {
    /// Replaces `best` by this axis's cheapest plane where it is cheaper: the sides'
    /// boxes and counts swept from the right, then each plane costed from the left.
    fn best_plane(&self, s: &SCtx, axis_bins: &[SBin], best: &mut Option<SpatialSplit>) {
        let nb = axis_bins.len();
        let mut right_box = [BoxA::EMPTY; MAX_BINS];
        let mut right_count = [0usize; MAX_BINS];
        let (mut acc, mut count) = (BoxA::EMPTY, 0);
        for i in (1..nb).rev() {
            acc = acc.union(axis_bins[i].bounds);
            count += axis_bins[i].exit as usize;
            right_box[i] = acc;
            right_count[i] = count;
        }
        let (mut acc, mut count) = (BoxA::EMPTY, 0);
        for i in 1..nb {
            acc = acc.union(axis_bins[i - 1].bounds);
            count += axis_bins[i - 1].entry as usize;
            let (nl, nr) = (count, right_count[i]);
            if nl == 0 || nr == 0 || nl + nr > self.max_refs {
                continue;
            }
            let cost = s.ctx.traversal_cost
                + (acc.half_area() * blocks(nl) + right_box[i].half_area() * blocks(nr)) * self.inv_area;
            if best.is_none_or(|b| cost < b.cost) {
                *best = Some(SpatialSplit {
                    axis: self.axis,
                    plane: self.grid.plane(self.axis, i),
                    cost,
                    left: acc,
                    right: right_box[i],
                    left_count: nl,
                    right_count: nr,
                });
            }
        }
    }
}

/// Distributes `refs` by the spatial split `sp`, clipping or unsplitting the
/// straddling ones; `None` if a side would be empty.
fn split_spatial(s: &SCtx, refs: &[Ref], sp: &SpatialSplit) -> Option<(Vec<Ref>, Vec<Ref>)> {
    let (axis, plane) = (sp.axis, sp.plane);
    let (al, ar) = (sp.left.half_area(), sp.right.half_area());
    let (nl, nr) = (sp.left_count as f32, sp.right_count as f32);
    let split_cost = al * nl + ar * nr;
    let mut left = Vec::with_capacity(sp.left_count);
    let mut right = Vec::with_capacity(sp.right_count);
    for r in refs {
        if r.bounds.max[axis] <= plane {
            left.push(*r);
        } else if r.bounds.min[axis] >= plane {
            right.push(*r);
        } else {
            let v = vertices(s.shapes, r);
            let lb = clip(r, v.as_ref(), axis, f32::NEG_INFINITY, plane);
            let rb = clip(r, v.as_ref(), axis, plane, f32::INFINITY);
            if is_empty(&lb) {
                right.push(*r);
            } else if is_empty(&rb) {
                left.push(*r);
            } else {
                let to_left = sp.left.union(r.bounds).half_area() * nl + ar * (nr - 1.0);
                let to_right = al * (nl - 1.0) + sp.right.union(r.bounds).half_area() * nr;
                if to_left < split_cost && to_left <= to_right {
                    left.push(*r);
                } else if to_right < split_cost {
                    right.push(*r);
                } else {
                    left.push(Ref { bounds: lb, ..*r });
                    right.push(Ref { bounds: rb, ..*r });
                }
            }
        }
    }
    (!left.is_empty() && !right.is_empty()).then_some((left, right))
}
