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

use super::branch::{Branch, Out, Queue};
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

impl Tree {
    /// The entries in the order the depth-first stack takes them (a branch, then its
    /// children, the last spawned first), sample after sample: `order`, each sample's
    /// ending at its `ends`, for the `roots` samples. Two passes over the nodes instead of
    /// a walk, whose every step waited on the last: children come after their parent, so
    /// a pass from the last node back counts each subtree's entries (`size`), and a pass
    /// forward puts each node's entry at its subtree's `start` and its children's
    /// subtrees after it, the last spawned first.
    fn depth_first(
        &self,
        roots: usize,
        (size, start): (&mut Vec<u32>, &mut Vec<u32>),
        (order, ends): (&mut Vec<u32>, &mut Vec<u32>),
    ) {
        let n = self.nodes.len();
        size.clear();
        size.resize(n, 0);
        for (i, node) in self.nodes.iter().enumerate().rev() {
            let kids = &self.kids[node.kids.0 as usize..node.kids.1 as usize];
            size[i] = u32::from(node.entry != NONE) + kids.iter().map(|&c| size[c as usize]).sum::<u32>();
        }
        start.clear();
        start.resize(n, 0);
        ends.clear();
        let mut at = 0;
        for (k, s) in size[..roots].iter().enumerate() {
            start[k] = at;
            at += s;
            ends.push(at);
        }
        order.clear();
        order.resize(at as usize, NONE);
        for (i, node) in self.nodes.iter().enumerate() {
            let mut pos = start[i];
            if node.entry != NONE {
                order[pos as usize] = node.entry;
                pos += 1;
            }
            for &c in self.kids[node.kids.0 as usize..node.kids.1 as usize].iter().rev() {
                start[c as usize] = pos;
                pos += size[c as usize];
            }
        }
    }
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
    /// The entries in depth-first order and where each sample's end; per node, the
    /// entries of its subtree and where they start in that order.
    order: Vec<u32>,
    ends: Vec<u32>,
    size: Vec<u32>,
    start: Vec<u32>,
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
            let root = Branch::root(ray, cone.width, seed(k), &());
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
        w.tree.depth_first(rays.len(), (&mut w.size, &mut w.start), (&mut w.order, &mut w.ends));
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

#[cfg(test)]
mod tests {
    use super::{NONE, Node, Tree};

    /// The order the depth-first stack takes: each root, then a popped node's entry and
    /// its children pushed in spawn order (so the last spawned comes out first).
    fn walked(tree: &Tree, roots: usize) -> (Vec<u32>, Vec<u32>) {
        let (mut order, mut ends, mut stack) = (Vec::new(), Vec::new(), Vec::new());
        for root in 0..roots as u32 {
            stack.push(root);
            while let Some(n) = stack.pop() {
                let node = tree.nodes[n as usize];
                if node.entry != NONE {
                    order.push(node.entry);
                }
                stack.extend_from_slice(&tree.kids[node.kids.0 as usize..node.kids.1 as usize]);
            }
            ends.push(order.len() as u32);
        }
        (order, ends)
    }

    fn ordered(tree: &Tree, roots: usize) -> (Vec<u32>, Vec<u32>) {
        let (mut size, mut start, mut order, mut ends) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        tree.depth_first(roots, (&mut size, &mut start), (&mut order, &mut ends));
        (order, ends)
    }

    #[test]
    fn entries_come_in_the_depth_first_stacks_order() {
        // Roots 0 and 1; 0 spawned 2 and 3, 1 spawned 4, 2 spawned 5; 1 added nothing.
        let node = |entry, kids| Node { entry, kids };
        let tree = Tree {
            nodes: vec![
                node(0, (0, 2)),
                node(NONE, (2, 3)),
                node(1, (3, 4)),
                node(2, (4, 4)),
                node(3, (4, 4)),
                node(4, (4, 4)),
            ],
            kids: vec![2, 3, 4, 5],
        };
        assert_eq!(ordered(&tree, 2), (vec![0, 2, 1, 4, 3], vec![4, 5]));
        assert_eq!(ordered(&tree, 2), walked(&tree, 2));
        // Random trees, spawned level by level as a pixel's are: up to 3 children a
        // node, a third of the nodes without an entry.
        let mut rng = crate::geom::SplitMix64(11);
        for _ in 0..200 {
            let roots = 1 + (rng.next_u64() % 9) as usize;
            let mut tree = Tree { nodes: vec![node(NONE, (0, 0)); roots], kids: Vec::new() };
            let mut entries = 0;
            let mut level: Vec<u32> = (0..roots as u32).collect();
            for _depth in 0..6 {
                let mut next = Vec::new();
                for &n in &level {
                    if !rng.next_u64().is_multiple_of(3) {
                        tree.nodes[n as usize].entry = entries;
                        entries += 1;
                    }
                    let first = tree.kids.len() as u32;
                    for _ in 0..rng.next_u64() % 4 {
                        let kid = tree.nodes.len() as u32;
                        tree.nodes.push(node(NONE, (0, 0)));
                        tree.kids.push(kid);
                        next.push(kid);
                    }
                    tree.nodes[n as usize].kids = (first, tree.kids.len() as u32);
                }
                level = next;
            }
            let (order, ends) = ordered(&tree, roots);
            assert_eq!((order.clone(), ends), walked(&tree, roots));
            assert_eq!(order.len() as u32, entries);
        }
    }
}
