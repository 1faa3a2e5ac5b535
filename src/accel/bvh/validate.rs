//! [`Bvh::validate`]: the tree's invariants, checked node by node, for tests and
//! debugging. Each check returns a description of the first violation it finds.

use std::collections::{HashMap, HashSet};

use glam::Vec3;

use super::node::Node;
use super::{Block, Bvh, LANES, MAX_DEPTH, WIDTH, builder, leaf};
use crate::geom::Aabb;

/// A primitive: (geometry id, primitive id).
type Id = (u32, u32);

fn contains(outer: &Aabb, inner: &Aabb) -> bool {
    outer.min.cmple(inner.min).all() && outer.max.cmpge(inner.max).all()
}

/// What the walk over the tree has met so far, to find what it meets twice or never.
struct Seen {
    blocks: Vec<bool>,
    nodes: Vec<bool>,
    /// Every primitive stored.
    ids: HashSet<Id>,
    /// With spatial splits: per primitive, its box and the union of its leaves' boxes.
    covered: HashMap<Id, (Aabb, Aabb)>,
    max_depth: usize,
}

/// A node still to check: its index, its box in its parent (none for the root), its depth.
type Pending = (usize, Option<Aabb>, usize);

impl Bvh {
    /// Checks the tree's invariants, for tests and debugging: every node's box
    /// holds its children's (or its primitives'), the leaves' block ranges cover
    /// every block exactly once, every node is referenced once, leaves respect the
    /// size bound, the depth fits the traversal stack, and every primitive is
    /// stored once (a partial block's padding lanes repeat their previous lane).
    ///
    /// # Errors
    /// A description of the first violation found.
    pub fn validate(&self) -> Result<(), String> {
        if self.primitives == 0 {
            return if self.nodes.is_empty() && self.blocks.is_empty() {
                Ok(())
            } else {
                Err("empty tree with nodes".into())
            };
        }
        let mut seen = Seen {
            blocks: vec![false; self.blocks.len()],
            nodes: vec![false; self.nodes.len()],
            ids: HashSet::with_capacity(self.primitives),
            covered: HashMap::new(),
            max_depth: 0,
        };
        let mut stack: Vec<Pending> = vec![(0, None, 1)];
        while let Some(pending) = stack.pop() {
            self.check_node(pending, &mut seen, &mut stack)?;
        }
        self.check_totals(&seen)
    }

    /// One node: referenced once, its children inside its box in its parent, its
    /// leaves checked, its interior children queued on `stack`.
    fn check_node(&self, (n, parent, depth): Pending, seen: &mut Seen, stack: &mut Vec<Pending>) -> Result<(), String> {
        let Some(node) = self.nodes.get(n) else {
            return Err(format!("child node {n} outside {} nodes", self.nodes.len()));
        };
        if std::mem::replace(&mut seen.nodes[n], true) {
            return Err(format!("node {n} referenced twice"));
        }
        let mut used = 0;
        for i in 0..WIDTH {
            let slot = node.slot(i);
            let bounds = slot.aabb();
            if bounds.is_empty() {
                if slot.count != 0 {
                    return Err(format!("empty box with primitives in node {n}"));
                }
                continue;
            }
            used += 1;
            if let Some(p) = parent
                && !contains(&p, &bounds)
            {
                return Err(format!("child {i} of node {n} outside its parent's box"));
            }
            if !slot.is_leaf() {
                stack.push((slot.offset as usize, Some(bounds), depth + 1));
                continue;
            }
            seen.max_depth = seen.max_depth.max(depth);
            self.check_leaf(&slot, &bounds, seen)?;
        }
        if used == 0 || (used == 1 && n != 0) {
            return Err(format!("node {n} with {used} children"));
        }
        Ok(())
    }

    /// One leaf of box `bounds`: its blocks inside the block array and in no other
    /// leaf, each of its primitives checked, at most `max_leaf_size` of them.
    fn check_leaf(&self, slot: &Node, bounds: &Aabb, seen: &mut Seen) -> Result<(), String> {
        let (triangles, spheres) = leaf::parts(slot.count);
        let first = slot.offset as usize;
        let Some(range) = self.blocks.get(first..first + triangles + spheres) else {
            return Err(format!("leaf blocks {first}+{} outside {}", triangles + spheres, self.blocks.len()));
        };
        let mut count = 0;
        let mut in_leaf = HashSet::new();
        for (j, block) in range.iter().enumerate() {
            if std::mem::replace(&mut seen.blocks[first + j], true) {
                return Err(format!("block {} in two leaves", first + j));
            }
            for lane in (0..LANES).filter(|&l| !block.is_padding(l)) {
                count += 1;
                let b = if j < triangles {
                    Aabb::from_points(block.triangle(lane).map(Vec3::from_array))
                } else {
                    let (c, r) = block.sphere(lane);
                    builder::sphere_bounds(c, r)
                };
                let at = Lane { block, index: first + j, lane, bounds: b };
                self.check_primitive(&at, bounds, &mut in_leaf, seen)?;
            }
        }
        if count > self.options.max_leaf_size {
            return Err(format!("leaf of {count} > {} primitives", self.options.max_leaf_size));
        }
        Ok(())
    }

    /// One primitive in a leaf of box `leaf`: inside the box and stored once, or with
    /// spatial splits, a piece of it that meets the box, once in this leaf.
    fn check_primitive(
        &self,
        at: &Lane,
        leaf: &Aabb,
        in_leaf: &mut HashSet<Id>,
        seen: &mut Seen,
    ) -> Result<(), String> {
        let (b, lane, index) = (at.bounds, at.lane, at.index);
        let id = (at.block.geom_id[lane], at.block.prim_id[lane]);
        if self.spatial {
            // A piece of the primitive: the leaf's box meets its box.
            let meet = Aabb { min: leaf.min.max(b.min), max: leaf.max.min(b.max) };
            if meet.min.cmpgt(meet.max).any() {
                return Err(format!("lane {lane} of block {index} misses its leaf's box"));
            }
            let c = seen.covered.entry(id).or_insert((b, *leaf));
            c.1 = c.1.union(*leaf);
            if !in_leaf.insert(id) {
                return Err(format!("primitive ({}, {}) twice in one leaf", id.0, id.1));
            }
            seen.ids.insert(id);
            return Ok(());
        }
        if !contains(leaf, &b) {
            return Err(format!("lane {lane} of block {index} outside its leaf's box"));
        }
        if !seen.ids.insert(id) {
            return Err(format!("primitive ({}, {}) stored twice", id.0, id.1));
        }
        Ok(())
    }

    /// After the walk: every block and node met, every primitive covered by its
    /// leaves and counted, the depth within the traversal stack's.
    fn check_totals(&self, seen: &Seen) -> Result<(), String> {
        if let Some(i) = seen.blocks.iter().position(|&s| !s) {
            return Err(format!("block {i} in no leaf"));
        }
        if let Some(n) = seen.nodes.iter().position(|&s| !s) {
            return Err(format!("node {n} unreachable"));
        }
        if let Some((id, _)) = seen.covered.iter().find(|(_, (b, leaves))| !contains(leaves, b)) {
            return Err(format!("primitive ({}, {}) not covered by its leaves' boxes", id.0, id.1));
        }
        if seen.ids.len() != self.primitives {
            return Err(format!("{} primitives stored, {} built", seen.ids.len(), self.primitives));
        }
        let max_depth = seen.max_depth;
        if max_depth > self.depth + 1 || self.depth >= MAX_DEPTH {
            return Err(format!("wide depth {max_depth} (binary {}, limit {MAX_DEPTH})", self.depth));
        }
        Ok(())
    }
}

/// One lane of a leaf's block: the block, its index in the block array, the lane and
/// the primitive's box.
struct Lane<'a> {
    block: &'a Block,
    index: usize,
    lane: usize,
    bounds: Aabb,
}
