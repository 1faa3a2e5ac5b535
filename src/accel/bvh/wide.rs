//! The wide tree that traversal walks: the binary SAH tree collapsed so that
//! every node holds up to [`WIDTH`] = 8 children, their boxes stored axis by axis
//! ("structure of arrays") so that 4-lane operations per plane test them all.
//!
//! Collapsing minimises the wide tree's surface area heuristic (H. Ylitie, T.
//! Karras, S. Laine, "Efficient Incoherent Ray Traversal on GPUs Through Compressed
//! Wide BVHs", High Performance Graphics 2017, §4.1, without merging leaves): a
//! dynamic program over the binary tree, bottom up, finds for every subtree and every
//! `k ≤` [`WIDTH`] the cheapest way to stand for it by at most `k` children of a wide
//! node, each either a binary leaf or a wide node of its own. The greedy rule (open
//! the largest child until there are eight) leaves nodes with few children and
//! opens children that are cheaper kept whole; on the 871k-triangle dragon the
//! optimal collapse makes 15.4k wide nodes instead of about 25k and traces 5–10%
//! faster. The boxes are copied unchanged from the binary tree, so the wide tree
//! bounds exactly what it did.

use super::node::{LANES, Node, NodePair, WIDTH, WideNode};

impl WideNode {
    pub(super) fn set(&mut self, i: usize, node: &Node) {
        let (g, l) = (i / 4, i % 4);
        for a in 0..3 {
            self.min[a][g][l] = node.bounds[0][a];
            self.max[a][g][l] = node.bounds[1][a];
        }
        self.count[i] = node.count;
        self.child[i] = node.offset;
    }
}

/// Half the surface area of a node's box.
fn half_area(n: &Node) -> f32 {
    let [lo, hi] = n.bounds;
    let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]].map(|x| x.max(0.0));
    e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
}

/// The SAH-optimal way to turn each binary subtree into at most `k` slots of a wide
/// node, for `k` up to [`WIDTH`]: per interior binary node, by the index of its
/// children's pair. Costs are in the builder's units: a leaf of `n` primitives costs
/// its half area times its ⌈n/4⌉ blocks, a wide node its half area times the
/// traversal cost, plus its children's costs.
struct Plan {
    /// `cost[p][k − 1]`: least SAH cost of the subtree as at most `k` slots.
    cost: Vec<[f32; WIDTH]>,
    /// `slots[p][k − 1]`: how many slots that takes; 1 means one wide node.
    slots: Vec<[u8; WIDTH]>,
    /// `left[p][j − 1]`: slots for the left child when the children fill `j` slots.
    left: Vec<[u8; WIDTH]>,
}

impl Plan {
    /// The plan for the tree of `pairs`, with `traversal_cost` per wide node visit
    /// (in block tests, [`super::BvhOptions::traversal_cost`]).
    fn new(pairs: &[NodePair], traversal_cost: f32) -> Plan {
        let n = pairs.len();
        let mut plan = Plan { cost: vec![[0.0; WIDTH]; n], slots: vec![[1; WIDTH]; n], left: vec![[1; WIDTH]; n] };
        // Children's pairs come after their parent's: build bottom-up.
        for p in (0..n).rev() {
            let (l, r) = (pairs[p].child(0), pairs[p].child(1));
            let slot_cost = |plan: &Plan, c: &Node, k: usize| {
                if c.is_leaf() {
                    half_area(c) * (c.count as usize).div_ceil(LANES) as f32
                } else {
                    plan.cost[c.offset as usize][k - 1]
                }
            };
            // Children spread over exactly j slots (j ≥ 2).
            let mut spread = [f32::INFINITY; WIDTH];
            for j in 2..=WIDTH {
                for kl in 1..j {
                    let c = slot_cost(&plan, &l, kl) + slot_cost(&plan, &r, j - kl);
                    if c < spread[j - 1] {
                        spread[j - 1] = c;
                        plan.left[p][j - 1] = kl as u8;
                    }
                }
            }
            let mut area_node = Node::EMPTY;
            for a in 0..3 {
                area_node.bounds[0][a] = l.bounds[0][a].min(r.bounds[0][a]);
                area_node.bounds[1][a] = l.bounds[1][a].max(r.bounds[1][a]);
            }
            let one = half_area(&area_node) * traversal_cost + spread[WIDTH - 1];
            plan.cost[p][0] = one;
            plan.slots[p][0] = 1;
            for k in 2..=WIDTH {
                let (prev, prev_slots) = (plan.cost[p][k - 2], plan.slots[p][k - 2]);
                if spread[k - 1] < prev {
                    plan.cost[p][k - 1] = spread[k - 1];
                    plan.slots[p][k - 1] = k as u8;
                } else {
                    plan.cost[p][k - 1] = prev;
                    plan.slots[p][k - 1] = prev_slots;
                }
            }
        }
        plan
    }

    /// Appends the children that the interior `node` spreads over, `k ≥ 2` at most.
    fn distribute(&self, node: &Node, k: usize, pairs: &[NodePair], out: &mut Vec<Node>) {
        let p = node.offset as usize;
        let kl = self.left[p][k - 1] as usize;
        self.gather(&pairs[p].child(0), kl, pairs, out);
        self.gather(&pairs[p].child(1), k - kl, pairs, out);
    }

    /// Appends the children that `node` stands for as at most `k` of them: itself
    /// (a leaf, or a wide node) or its children spread further.
    fn gather(&self, node: &Node, k: usize, pairs: &[NodePair], out: &mut Vec<Node>) {
        if node.is_leaf() {
            out.push(*node);
            return;
        }
        let slots = self.slots[node.offset as usize][k - 1] as usize;
        if slots == 1 {
            out.push(*node);
        } else {
            self.distribute(node, slots, pairs, out);
        }
    }
}

/// Collapses the binary tree (`root`, `pairs`) into wide nodes, root first, with
/// the SAH-optimal choice of children (see [`Plan`]) at `traversal_cost` per node.
/// An empty tree gives no nodes; a root leaf gives one node with one used slot.
pub(super) fn collapse(root: Node, pairs: &[NodePair], traversal_cost: f32) -> Vec<WideNode> {
    if !root.is_leaf() && pairs.is_empty() {
        return Vec::new();
    }
    let plan = Plan::new(pairs, traversal_cost);
    let mut nodes = Vec::with_capacity(pairs.len() / 4 + 1);
    nodes.push(WideNode::EMPTY);
    // (wide node index to fill, binary node it stands for)
    let mut todo = vec![(0usize, root)];
    let mut kids = Vec::with_capacity(WIDTH);
    while let Some((index, node)) = todo.pop() {
        kids.clear();
        if node.is_leaf() {
            // Only the root can be a leaf here.
            kids.push(node);
        } else {
            plan.distribute(&node, WIDTH, pairs, &mut kids);
        }
        let mut wide = WideNode::EMPTY;
        for (i, kid) in kids.iter().enumerate() {
            if kid.is_leaf() {
                wide.set(i, kid);
            } else {
                let child = nodes.len();
                nodes.push(WideNode::EMPTY);
                wide.set(i, &Node { offset: child as u32, ..*kid });
                todo.push((child, *kid));
            }
        }
        nodes[index] = wide;
    }
    nodes
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::accel::bvh::BvhOptions;
    use crate::accel::bvh::builder::{build_tree, collect_refs};
    use crate::geom::Shape;
    use crate::geom::shape::generate;

    /// The SAH cost of the wide subtree under node `i`, in [`Plan`]'s units (slot
    /// counts are still primitive counts before packing).
    fn cost(nodes: &[WideNode], i: usize, traversal_cost: f32) -> f64 {
        (0..WIDTH)
            .map(|s| nodes[i].slot(s))
            .filter(|slot| !slot.aabb().is_empty())
            .map(|slot| {
                let area = f64::from(half_area(&slot));
                if slot.is_leaf() {
                    area * (slot.count as usize).div_ceil(LANES) as f64
                } else {
                    area * f64::from(traversal_cost) + cost(nodes, slot.offset as usize, traversal_cost)
                }
            })
            .sum()
    }

    /// The greedy collapse (open the largest interior child until there are
    /// [`WIDTH`]), as a reference.
    fn greedy(root: Node, pairs: &[NodePair]) -> Vec<WideNode> {
        let mut nodes = vec![WideNode::EMPTY];
        let mut todo = vec![(0usize, root)];
        while let Some((index, node)) = todo.pop() {
            let mut kids = vec![pairs[node.offset as usize].child(0), pairs[node.offset as usize].child(1)];
            while kids.len() < WIDTH {
                let best = (0..kids.len())
                    .filter(|&i| !kids[i].is_leaf())
                    .max_by(|&a, &b| half_area(&kids[a]).total_cmp(&half_area(&kids[b])));
                let Some(i) = best else { break };
                let pair = &pairs[kids[i].offset as usize];
                kids[i] = pair.child(0);
                kids.push(pair.child(1));
            }
            let mut wide = WideNode::EMPTY;
            for (i, kid) in kids.iter().enumerate() {
                if kid.is_leaf() {
                    wide.set(i, kid);
                } else {
                    nodes.push(WideNode::EMPTY);
                    wide.set(i, &Node { offset: nodes.len() as u32 - 1, ..*kid });
                    todo.push((nodes.len() - 1, *kid));
                }
            }
            nodes[index] = wide;
        }
        nodes
    }

    #[test]
    fn collapse_reaches_the_planned_cost_and_beats_the_greedy_rule() {
        for (n, leaf, traversal_cost) in [(3000, 16, 4.0), (5000, 4, 1.0), (20000, 8, 2.0)] {
            let mesh = generate::triangle_soup(n, 4.0 / (n as f32).sqrt(), n as u64);
            let shapes = vec![Shape::Triangles(Arc::new(mesh))];
            let mut refs = collect_refs(&shapes);
            let options = BvhOptions { max_leaf_size: leaf, traversal_cost, ..BvhOptions::default() };
            let tree = build_tree(&mut refs, &options);
            let plan = Plan::new(&tree.pairs, traversal_cost);
            let nodes = collapse(tree.root, &tree.pairs, traversal_cost);
            let optimal = cost(&nodes, 0, traversal_cost);
            let planned =
                f64::from(plan.cost[tree.root.offset as usize][0]) - f64::from(half_area(&tree.root) * traversal_cost);
            assert!((optimal - planned).abs() <= 1e-4 * optimal, "{n}: tree {optimal}, plan {planned}");
            let reference = greedy(tree.root, &tree.pairs);
            let greedy_cost = cost(&reference, 0, traversal_cost);
            assert!(optimal <= greedy_cost * (1.0 + 1e-5), "{n}: optimal {optimal} > greedy {greedy_cost}");
            assert!(nodes.len() <= reference.len(), "{n}: {} nodes, greedy {}", nodes.len(), reference.len());
        }
    }
}
