//! A pixel's ray trees traced level by level: every camera sample's first hit is
//! shaded, then all the reflected and refracted rays that spawned are traced, one
//! after the other, and shaded, and so on until no branch is left; the shadow rays of
//! every level wait in the pixel's record ([`Deferred`]) and are answered at the end.
//!
//! What it buys: the hits of a whole level are known before any of them is shaded, so
//! where the meshes outgrow the caches their triangles are read first, in one pass
//! ([`Whitted::touch`]), and their cache misses overlap instead of stalling the
//! shading one by one. On the 871k-triangle glass dragon that is 8% of the render
//! (Embree and our BVH alike); small scenes, whose meshes stay in cache, gain or lose
//! 1–3%.
//!
//! The images are the same bits as depth first. A branch gives the same hit, children,
//! seeds and record whatever the order it is shaded in; only the order of the record's
//! entries changes, and with it the order of the sums. So the branches' tree is kept
//! ([`Tree`]: each node's entry and its children, in the order they spawned), and
//! once the pixel is done its entries are put back in the order the depth-first stack
//! visits them: a branch, then its children, the last spawned first.

use super::branch::{Branch, Out, Primary, Queue};
use super::{Deferred, Whitted};
use crate::accel::Hit;
use crate::color::Rgb;
use crate::geom::Ray;
use crate::integrator::camera::Cone;
use crate::integrator::stats::RenderStats;

/// No entry: the branch added nothing to its sample.
const NONE: u32 = u32::MAX;

/// A branch of a pixel's trees: its entry in the record (or [`NONE`]) and its
/// children, a range of [`Tree::kids`].
#[derive(Clone, Copy, Debug)]
struct Node {
    entry: u32,
    kids: (u32, u32),
}

/// The branches of a pixel's trees: the samples' roots (nodes `0..n`, in sample
/// order), then the rest in the order they spawned.
#[derive(Debug, Default)]
struct Tree {
    nodes: Vec<Node>,
    /// The children of every node, node by node.
    kids: Vec<u32>,
}

/// The scratch space of one pixel's level-by-level trace, reused from pixel to pixel.
#[derive(Debug, Default)]
pub(crate) struct Wavefront {
    tree: Tree,
    /// The branches of the level being shaded, each with its node, their rays and
    /// their hits.
    level: Vec<(Branch<Rgb>, u32)>,
    rays: Vec<Ray>,
    hits: Vec<Option<Hit>>,
    /// The branches of the next level.
    next: Vec<(Branch<Rgb>, u32)>,
    /// The entries in depth-first order, where each sample's end, and the walk's stack.
    order: Vec<u32>,
    ends: Vec<u32>,
    stack: Vec<u32>,
}

/// Where a branch being shaded sends its children: each becomes a node of the tree
/// and a branch of the next level (all carry every channel in RGB).
struct Spawned<'s> {
    tree: &'s mut Tree,
    next: &'s mut Vec<(Branch<Rgb>, u32)>,
}

impl Spawned<'_> {
    #[inline]
    fn push(&mut self, b: Branch<Rgb>) {
        let node = self.tree.nodes.len() as u32;
        self.tree.nodes.push(Node { entry: NONE, kids: (0, 0) });
        self.tree.kids.push(node);
        self.next.push((b, node));
    }
}

impl Queue<Rgb> for Spawned<'_> {
    #[inline]
    fn full(&mut self, b: Branch<Rgb>) {
        self.push(b);
    }

    #[inline]
    fn single(&mut self, b: Branch<Rgb>) {
        debug_assert!(false, "one-wavelength branches in RGB transport");
        self.push(b);
    }
}

impl Whitted<'_> {
    /// Records in `d` the camera samples of one pixel, level by level (see the module):
    /// sample `k` is the ray `rays[k]` with its closest hit `hits[k]` and the seed
    /// `seed(k)`; every sample's cone is `cone`. `d` ends as [`Whitted::radiance`]
    /// would leave it, sample after sample.
    pub(in crate::integrator) fn pixel(
        &self,
        (rays, hits): (&[Ray], &[Option<Hit>]),
        cone: Cone,
        seed: impl Fn(usize) -> u64,
        (d, w): (&mut Deferred<Rgb>, &mut Wavefront),
        stats: &mut RenderStats,
    ) {
        let spread = cone.spread;
        w.tree.nodes.clear();
        w.tree.kids.clear();
        w.tree.nodes.resize(rays.len(), Node { entry: NONE, kids: (0, 0) });
        w.next.clear();
        for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            let root = Branch::root(&Primary { ray, hit: *hit, cone, seed: seed(k) }, &());
            self.shade_node((&root, k as u32, spread), hit.as_ref(), d, (&mut w.tree, &mut w.next), stats);
        }
        while !w.next.is_empty() {
            std::mem::swap(&mut w.level, &mut w.next);
            w.next.clear();
            w.rays.clear();
            w.rays.extend(w.level.iter().map(|(b, _)| b.ray));
            w.hits.clear();
            w.hits.resize(w.rays.len(), None);
            self.accel.intersect_each(&w.rays, &mut w.hits);
            self.touch(&w.hits);
            for ((branch, node), hit) in w.level.iter().zip(&w.hits) {
                self.shade_node((branch, *node, spread), hit.as_ref(), d, (&mut w.tree, &mut w.next), stats);
            }
        }
        // The entries in the order the depth-first stack takes them.
        w.order.clear();
        w.ends.clear();
        for root in 0..rays.len() as u32 {
            w.stack.push(root);
            while let Some(n) = w.stack.pop() {
                let node = w.tree.nodes[n as usize];
                if node.entry != NONE {
                    w.order.push(node.entry);
                }
                w.stack.extend_from_slice(&w.tree.kids[node.kids.0 as usize..node.kids.1 as usize]);
            }
            w.ends.push(w.order.len() as u32);
        }
        d.reorder(&w.order, &w.ends);
    }

    /// Shades branch `b` (node `node`, its cone spreading by `spread`) at `hit`,
    /// recording its entry in `d` and its children in `tree` and `next`.
    #[inline(always)]
    fn shade_node(
        &self,
        (b, node, spread): (&Branch<Rgb>, u32, f32),
        hit: Option<&Hit>,
        d: &mut Deferred<Rgb>,
        (tree, next): (&mut Tree, &mut Vec<(Branch<Rgb>, u32)>),
        stats: &mut RenderStats,
    ) {
        let before = d.len();
        let first = tree.kids.len() as u32;
        self.shade((b, spread), hit, &(), &mut Out::Later(d), &mut Spawned { tree, next }, stats);
        debug_assert!(d.len() <= before + 1, "a branch adds one entry at most");
        let n = &mut tree.nodes[node as usize];
        if d.len() > before {
            n.entry = before as u32;
        }
        n.kids = (first, tree.kids.len() as u32);
    }
}
