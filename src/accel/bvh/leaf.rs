//! Leaf storage: primitives packed four to a [`Block`], each coordinate stored lane
//! by lane ("structure of arrays") so that one 4-wide watertight test covers four
//! triangles, and packed in leaf order so that a leaf is a contiguous run of blocks.
//!
//! A leaf's blocks hold its triangles first, then its spheres; the leaf's slot in its
//! [`super::WideNode`] records both block counts (see [`code`]). A block that is not
//! full repeats its last primitive in the unused lanes: the copy gives the same hit
//! with the same ids, so no lane mask is needed.

use glam::{Vec3, Vec4};

use super::node::{Block, LANES, Ref, WIDTH, WideNode};
use super::pages::PageArray;
use crate::geom::Shape;

impl Block {
    /// The block of `refs` (1 to 4, all triangles or all spheres), read from `shapes`.
    fn new(shapes: &[Shape], refs: &[Ref]) -> Block {
        let mut block = Block { v: [[Vec4::ZERO; 3]; 3], geom_id: [0; LANES], prim_id: [0; LANES] };
        for lane in 0..LANES {
            let r = &refs[lane.min(refs.len() - 1)];
            let v = match &shapes[r.geom_id as usize] {
                Shape::Triangles(mesh) => mesh.triangle(r.prim_id as usize).expect("validated when collected"),
                Shape::Spheres(spheres) => {
                    let s = spheres[r.prim_id as usize];
                    [s.center, Vec3::new(s.radius, 0.0, 0.0), Vec3::ZERO]
                }
            };
            for (k, p) in v.iter().enumerate() {
                for axis in 0..3 {
                    block.v[k][axis][lane] = p[axis];
                }
            }
            block.geom_id[lane] = r.geom_id;
            block.prim_id[lane] = r.prim_id;
        }
        block
    }
}

/// The leaf code of a [`WideNode`] slot: triangle blocks in the low byte, sphere
/// blocks in the next one (a leaf holds at most 255 primitives, so 64 blocks of each).
#[inline]
#[must_use]
pub fn code(triangle_blocks: usize, sphere_blocks: usize) -> u32 {
    (triangle_blocks | sphere_blocks << 8) as u32
}

/// Triangle and sphere block counts of a leaf [`code`].
#[inline]
#[must_use]
pub fn parts(code: u32) -> (usize, usize) {
    ((code & 0xff) as usize, (code >> 8 & 0xff) as usize)
}

/// Packs the primitives of every leaf of `nodes` into blocks, leaf by leaf in the
/// order of `refs` (the builder's depth-first order), and rewrites each leaf slot
/// from its range of `refs` to its first block and leaf [`code`]. Reorders each
/// leaf's references so that triangles come first.
///
/// With `dedup` (spatial splits), the pieces of one primitive in one leaf are
/// merged: the leaf stores it once. The blocks go on huge pages when there are
/// enough of them (see [`super::pages`]).
pub(super) fn pack(shapes: &[Shape], refs: &mut [Ref], nodes: &mut [WideNode], dedup: bool) -> PageArray<Block> {
    // (first reference, reference count, node, slot)
    let mut leaves: Vec<(u32, u32, u32, u32)> = Vec::new();
    for (n, node) in nodes.iter().enumerate() {
        for slot in 0..WIDTH {
            if node.count[slot] > 0 {
                leaves.push((node.child[slot], node.count[slot], n as u32, slot as u32));
            }
        }
    }
    leaves.sort_unstable_by_key(|l| l.0);
    // Per block: its first reference and how many it holds.
    let mut blocks: Vec<(usize, usize)> = Vec::with_capacity(refs.len() / 2);
    for &(first, count, n, slot) in &leaves {
        let (first, mut count) = (first as usize, count as usize);
        if dedup {
            count = dedup_leaf(&mut refs[first..first + count]);
        }
        let leaf = &mut refs[first..first + count];
        let triangles = leaf.iter().filter(|r| !r.sphere).count();
        if triangles != 0 && triangles != count {
            leaf.sort_by_key(|r| r.sphere);
        }
        let start = blocks.len();
        for (from, to) in [(first, first + triangles), (first + triangles, first + count)] {
            blocks.extend((from..to).step_by(LANES).map(|s| (s, (to - s).min(LANES))));
        }
        let tb = triangles.div_ceil(LANES);
        let sb = (count - triangles).div_ceil(LANES);
        let node = &mut nodes[n as usize];
        node.child[slot as usize] = start as u32;
        node.count[slot as usize] = code(tb, sb);
    }
    let refs = &*refs;
    PageArray::from_fn(blocks.len(), true, |b| {
        let (s, n) = blocks[b];
        Block::new(shapes, &refs[s..s + n])
    })
}

/// Moves the first reference to each primitive of `leaf` to its front, in order;
/// returns how many there are.
fn dedup_leaf(leaf: &mut [Ref]) -> usize {
    let mut unique = 0;
    for i in 0..leaf.len() {
        let r = leaf[i];
        if !leaf[..unique].iter().any(|u| u.geom_id == r.geom_id && u.prim_id == r.prim_id) {
            leaf[unique] = r;
            unique += 1;
        }
    }
    unique
}
