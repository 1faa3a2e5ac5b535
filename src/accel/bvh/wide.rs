//! The wide tree that traversal walks: the binary SAH tree collapsed so that
//! every node holds up to [`WIDTH`] = 8 children, their boxes stored axis by axis
//! ("structure of arrays") so that 4-lane operations per plane test them all.
//!
//! Collapsing follows the usual greedy rule: starting from a node's two children,
//! the interior child with the largest surface area is replaced by its own two
//! children until there are [`WIDTH`] or only leaves are left. The boxes are copied
//! unchanged from the binary tree, so the wide tree bounds exactly what it did.

use glam::Vec4;

use super::{Node, NodePair};

/// Children per wide node.
pub const WIDTH: usize = 8;

/// 4-lane groups per plane of a wide node.
pub const GROUPS: usize = WIDTH / 4;

/// A node of the wide tree: up to [`WIDTH`] children, each an interior node (`count
/// == 0`, `child` its index in the node array) or a leaf (`count` its leaf code,
/// see [`super::leaf::code`], `child` its first block). Unused slots hold an empty
/// box (min = +∞, max = −∞) that no ray hits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct WideNode {
    /// Per axis, the children's box minima, four children to a group.
    pub min: [[Vec4; GROUPS]; 3],
    /// Per axis, the children's box maxima, four children to a group.
    pub max: [[Vec4; GROUPS]; 3],
    /// Per child: node index (interior) or first block (leaf).
    pub child: [u32; WIDTH],
    /// Per child: leaf code; 0 for interior children and unused slots.
    pub count: [u32; WIDTH],
}

impl WideNode {
    /// A node with every slot unused.
    pub const EMPTY: WideNode = WideNode {
        min: [[Vec4::INFINITY; GROUPS]; 3],
        max: [[Vec4::NEG_INFINITY; GROUPS]; 3],
        child: [0; WIDTH],
        count: [0; WIDTH],
    };

    /// Slot `i` as a binary [`Node`] (an unused slot gives an empty box).
    #[must_use]
    pub fn slot(&self, i: usize) -> Node {
        let (g, l) = (i / 4, i % 4);
        Node {
            bounds: [
                [self.min[0][g][l], self.min[1][g][l], self.min[2][g][l]],
                [self.max[0][g][l], self.max[1][g][l], self.max[2][g][l]],
            ],
            offset: self.child[i],
            count: self.count[i],
        }
    }

    fn set(&mut self, i: usize, node: &Node) {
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

/// Collapses the binary tree (`root`, `pairs`) into wide nodes, root first. An
/// empty tree gives no nodes; a root leaf gives one node with one used slot.
/// Returns the nodes and the depth of the deepest wide leaf.
pub(super) fn collapse(root: Node, pairs: &[NodePair]) -> (Vec<WideNode>, usize) {
    if !root.is_leaf() && pairs.is_empty() {
        return (Vec::new(), 0);
    }
    let mut nodes = Vec::with_capacity(pairs.len() / 2 + 1);
    nodes.push(WideNode::EMPTY);
    // (wide node index to fill, binary node it stands for, depth)
    let mut todo = vec![(0usize, root, 1usize)];
    let mut max_depth = 0;
    while let Some((index, node, depth)) = todo.pop() {
        let mut kids = [Node::EMPTY; WIDTH];
        let mut k = 1;
        kids[0] = node;
        if node.is_leaf() {
            // Only the root can be a leaf here.
        } else {
            loop {
                // Open the interior child with the largest area.
                let best = (0..k)
                    .filter(|&i| !kids[i].is_leaf())
                    .max_by(|&a, &b| half_area(&kids[a]).total_cmp(&half_area(&kids[b])));
                let Some(i) = best else { break };
                if k == WIDTH {
                    break;
                }
                let pair = &pairs[kids[i].offset as usize];
                kids[i] = pair.child(0);
                kids[k] = pair.child(1);
                k += 1;
            }
        }
        let mut wide = WideNode::EMPTY;
        for (i, kid) in kids[..k].iter().enumerate() {
            if kid.is_leaf() {
                max_depth = max_depth.max(depth);
                wide.set(i, kid);
            } else {
                let child = nodes.len();
                nodes.push(WideNode::EMPTY);
                wide.set(i, &Node { offset: child as u32, ..*kid });
                todo.push((child, *kid, depth + 1));
            }
        }
        nodes[index] = wide;
    }
    (nodes, max_depth)
}
