//! The BVH's node and leaf types, whose layouts the SIMD kernels rely on: pinned here
//! at compile time, size and alignment.
//!
//! * [`Node`] (32 B): a binary node, the build's output; two children share one
//!   64-byte, cache-line-aligned [`NodePair`], stored plane by plane.
//! * [`WideNode`] (`96·GROUPS + 8·WIDTH` B, 64-aligned): up to [`WIDTH`] = 8 children,
//!   structure of arrays, what traversal walks.
//! * [`Block`] (176 B, 16-aligned): [`LANES`] = 4 primitives, coordinates lane by lane.
//! * `Ref` (48 B): a primitive during the build; `BoxA`, its bounds in SIMD layout.

use glam::{Vec3, Vec3A, Vec4};

use crate::geom::Aabb;

/// A node: a box and either two children or a range of primitives.
///
/// Interior nodes (`count == 0`) hold the index of their children's [`NodePair`] in
/// `offset`; leaves hold their first primitive in `offset` and `count ≥ 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Node {
    /// `[min, max]` corners of the box.
    pub bounds: [[f32; 3]; 2],
    /// Children pair (interior) or first primitive (leaf).
    pub offset: u32,
    /// Number of primitives; 0 for interior nodes.
    pub count: u32,
}

impl Node {
    /// The empty interior placeholder.
    pub const EMPTY: Node = Node { bounds: [[f32::INFINITY; 3], [f32::NEG_INFINITY; 3]], offset: 0, count: 0 };

    /// A node over `bounds`.
    #[must_use]
    pub fn new(bounds: Aabb, offset: u32, count: u32) -> Self {
        Node { bounds: [bounds.min.to_array(), bounds.max.to_array()], offset, count }
    }

    /// True for leaves.
    #[inline]
    #[must_use]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    /// The node's box.
    #[must_use]
    pub fn aabb(&self) -> Aabb {
        Aabb { min: Vec3::from_array(self.bounds[0]), max: Vec3::from_array(self.bounds[1]) }
    }
}

/// The two children of an interior node: two 32-byte [`Node`]s in one 64-byte
/// cache line, with the boxes stored plane by plane so that one 4-wide operation
/// per axis tests both (lanes: child 0's min, child 1's min, child 0's max, child 1's max).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct NodePair {
    /// The x, y and z planes: `(min₀, min₁, max₀, max₁)` each.
    pub planes: [Vec4; 3],
    /// Each child's [`Node::offset`].
    pub offset: [u32; 2],
    /// Each child's [`Node::count`].
    pub count: [u32; 2],
}

impl NodePair {
    /// The pair holding `children`.
    #[must_use]
    pub fn new(children: [Node; 2]) -> Self {
        let [a, b] = children;
        let axis = |k: usize| Vec4::new(a.bounds[0][k], b.bounds[0][k], a.bounds[1][k], b.bounds[1][k]);
        NodePair { planes: [axis(0), axis(1), axis(2)], offset: [a.offset, b.offset], count: [a.count, b.count] }
    }

    /// Child `i` (0 or 1) as a [`Node`].
    #[must_use]
    pub fn child(&self, i: usize) -> Node {
        let [x, y, z] = self.planes.map(|p| p.to_array());
        Node {
            bounds: [[x[i], y[i], z[i]], [x[2 + i], y[2 + i], z[2 + i]]],
            offset: self.offset[i],
            count: self.count[i],
        }
    }
}

/// Children per wide node.
pub const WIDTH: usize = 8;

/// 4-lane groups per plane of a wide node.
pub const GROUPS: usize = WIDTH / 4;

/// A node of the wide tree: up to [`WIDTH`] children, each an interior node (`count
/// == 0`, `child` its index in the node array) or a leaf (`count` its leaf code,
/// see [`super::leaf::code`], `child` its first block). Unused slots hold an empty
/// box (min = +∞, max = −∞) that no ray hits.
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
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
}

/// Primitives per block.
pub const LANES: usize = 4;

/// Four primitives, coordinates lane by lane (176 bytes).
///
/// Triangle blocks: `v[k][axis]` holds coordinate `axis` of vertex `k` of each lane's
/// triangle. Sphere blocks: `v[0]` holds the centers, `v[1][0]` the radii.
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(16))]
pub struct Block {
    /// Per vertex, per axis, the four lanes' coordinates.
    pub v: [[Vec4; 3]; 3],
    /// Index of each lane's shape.
    pub geom_id: [u32; LANES],
    /// Index of each lane's primitive in its shape.
    pub prim_id: [u32; LANES],
}

impl Block {
    /// The vertices of lane `i`'s triangle.
    #[inline]
    #[must_use]
    pub fn triangle(&self, i: usize) -> [[f32; 3]; 3] {
        self.v.map(|p| [p[0][i], p[1][i], p[2][i]])
    }

    /// Center and radius of lane `i`'s sphere.
    #[inline]
    #[must_use]
    pub fn sphere(&self, i: usize) -> (Vec3, f32) {
        let c = self.v[0];
        (Vec3::new(c[0][i], c[1][i], c[2][i]), self.v[1][0][i])
    }

    /// True when lane `i` only repeats lane `i − 1` (padding of a partial block).
    #[must_use]
    pub fn is_padding(&self, i: usize) -> bool {
        i > 0 && self.geom_id[i] == self.geom_id[i - 1] && self.prim_id[i] == self.prim_id[i - 1]
    }
}

/// An axis-aligned box in SIMD registers, for the build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BoxA {
    pub min: Vec3A,
    pub max: Vec3A,
}

/// A primitive during the build: its bounds, kept in SIMD registers' layout so
/// that binning and partitioning convert nothing, its ids and kind (48 bytes).
#[derive(Clone, Copy, Debug)]
pub(super) struct Ref {
    pub bounds: BoxA,
    pub geom_id: u32,
    pub prim_id: u32,
    /// A sphere (else a triangle).
    pub sphere: bool,
}

const _: () = assert!(size_of::<Node>() == 32);
const _: () = assert!(size_of::<NodePair>() == 64 && align_of::<NodePair>() == 64);
const _: () = assert!(size_of::<WideNode>() == 96 * GROUPS + 8 * WIDTH && align_of::<WideNode>() == 64);
const _: () = assert!(size_of::<Block>() == 176 && align_of::<Block>() == 16);
const _: () = assert!(size_of::<Ref>() == 48);
