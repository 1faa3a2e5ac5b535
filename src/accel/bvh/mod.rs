//! snell's own bounding volume hierarchy: one binary BVH over every valid
//! triangle and sphere of a scene, answering the same queries as Embree.
//!
//! * Build: binned surface-area heuristic over centroid bounds, all three axes
//!   per node, parallel with rayon above a size threshold, partitioning one
//!   reference array in place (I. Wald, "On fast Construction of SAH-based
//!   Bounding Volume Hierarchies", IEEE Symposium on Interactive Ray Tracing 2007).
//!   Optionally ([`Bvh::build_spatial`]) spatial splits that clip straddling
//!   triangles into both children (SBVH, see `spatial.rs`); off by default, as
//!   on the dragon they gain a few percent on incoherent rays for over twice
//!   Embree's build time.
//! * Layout: 32-byte nodes; the two children of an interior node are adjacent
//!   and share one 64-byte, cache-line-aligned `NodePair`, stored plane by
//!   plane so one 4-wide SIMD test covers both boxes; the binary tree is then
//!   collapsed into 8-wide nodes (`WideNode`) with the children that minimise
//!   the wide tree's SAH (a dynamic program over the binary tree, H. Ylitie, T.
//!   Karras, S. Laine, HPG 2017), tested four children at a time. Primitives are
//!   copied into leaf order four to a `Block`, coordinates lane by lane, so a leaf is a run of
//!   blocks and one 4-wide watertight test covers four triangles; the SAH counts
//!   leaf cost in blocks (Embree's triangle4 leaves). Nodes and blocks of a large
//!   tree live on transparent huge pages where the system has them (`pages.rs`),
//!   as Embree's do.
//! * Kernels ([`Kernel`]): portable 4-lane code, and on x86-64 CPUs with AVX2
//!   (detected once at run time) all eight children of a wide node in one 8-lane
//!   slab test (each axis's near and far planes picked by an index fixed per ray) and
//!   two blocks in one 8-lane triangle test (a leaf's odd block alone in a 4-lane
//!   one), bit-identical to the portable ones.
//! * Traversal: a short stack (a ray that would overflow it starts over with
//!   one that any tree fits), all children's boxes tested at their parent (and
//!   prefetched when hit), nearest child first for closest hits, the conservative slab test of pbrt-v4 (M. Pharr, W. Jakob,
//!   G. Humphreys, "Physically Based Rendering", 4th ed., §6.8 and §7.3).
//! * Packets (`packet.rs`): [`Accel::intersect_batch`] traces [`PACKET`] consecutive
//!   rays (a tile's camera rays) through the tree together, one ray per SIMD lane:
//!   each child box is tested against the whole packet, children are visited in the
//!   order of the packet's nearest entry and carry the mask of the rays that entered
//!   them, and each ray runs the single-ray leaf tests; the hits are
//!   [`Accel::intersect`]'s. On with [`Bvh::set_packets`] (`packet_width: Some(w)`,
//!   w > 1); off by default: they trace the dragon's camera rays at 1.04–1.06 the
//!   rate of single rays (`snell bench`: `bvh-packets` against `bvh`), but in an
//!   exact tie between two primitives a packet may keep the other one.
//! * Primitives: the watertight ray/triangle test (S. Woop, C. Benthin, I. Wald,
//!   "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013) and the
//!   cancellation-free ray/sphere test (E. Haines, J. Günther, T. Akenine-Möller,
//!   "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems, ch. 7,
//!   2019).
//!
//! Semantics match the Embree backend: geometry id = index of the shape, primitive
//! id = index of the triangle or sphere in its shape, Embree's barycentrics, no
//! face culling, hits with `t_min ≤ t ≤ t_max`, invalid primitives skipped at build
//! and invalid rays missing.

// Intrinsics that read and write memory (loads and stores) are unsafe; each such
// block there is small and says why it is sound.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx2;
mod batch;
mod builder;
mod intersect;
mod leaf;
mod nearest;
mod node;
mod packet;
mod pages;
mod spatial;
mod traverse;
mod two_level;
mod validate;
mod wide;

pub use builder::MAX_BINS;
/// The sphere test of our BVH's leaves and its hit's unnormalized normal, which
/// Embree's user-geometry spheres call too.
#[cfg(feature = "embree")]
pub(crate) use intersect::{sphere as sphere_hit, sphere_offset};
pub(crate) use node::{Block, LANES, WIDTH, WideNode};
pub use packet::PACKET;
pub use spatial::SpatialSplits;
pub use two_level::TwoLevel;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_batch;
#[cfg(test)]
mod tests_offset;
#[cfg(test)]
mod tests_packet;
#[cfg(test)]
mod tests_random;
#[cfg(test)]
mod tests_spatial;

use std::sync::OnceLock;
use std::time::Instant;

use crate::accel::{Accel, AccelInfo, Backend, Hit};
use crate::geom::{Ray, Shape};
use pages::PageArray;

/// Build parameters of the BVH.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhOptions {
    /// SAH bins per axis (clamped to `2..=`[`MAX_BINS`]).
    pub bins: usize,
    /// Most primitives in one leaf (clamped to `1..=255`). Nodes at or below this
    /// size become leaves when the SAH says a split does not pay.
    pub max_leaf_size: usize,
    /// Cost of visiting an interior node, in units of one test of a block of four
    /// primitives (SAH constant; a leaf of n primitives costs ⌈n/4⌉). The default, 1,
    /// gives the dragon leaves of 1.0 block tests a visit against 1.8 at 4, and
    /// incoherent rays 9% fewer instructions and 21% fewer L1 misses (callgrind), for a
    /// tree of 56 B a triangle instead of 51.
    pub traversal_cost: f32,
    /// Spatial splits (SBVH); [`SpatialSplits::OFF`] by default.
    pub spatial: SpatialSplits,
}

impl Default for BvhOptions {
    fn default() -> Self {
        BvhOptions { bins: 32, max_leaf_size: 16, traversal_cost: 1.0, spatial: SpatialSplits::OFF }
    }
}

/// The SIMD kernels that a [`Bvh`]'s queries run. Both give bit-identical
/// results; [`Kernel::detect`] picks the fastest that the CPU supports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Portable 4-lane code (glam: SSE2 on x86-64, scalar elsewhere).
    Portable,
    /// 8-lane AVX2 tests of a wide node's children and of two triangle blocks at
    /// once (x86-64 CPUs with AVX2 and FMA).
    Avx2,
}

impl Kernel {
    /// The environment variable that, set to anything but `""` or `0`, makes
    /// [`Kernel::detect`] choose [`Kernel::Portable`].
    pub const DISABLE_ENV: &str = "SNELL_NO_SIMD";

    /// The fastest kernel this CPU supports, unless [`Kernel::DISABLE_ENV`] is
    /// set. Determined once per process.
    #[must_use]
    pub fn detect() -> Kernel {
        static DETECTED: OnceLock<Kernel> = OnceLock::new();
        *DETECTED.get_or_init(|| {
            let disabled = std::env::var_os(Self::DISABLE_ENV).is_some_and(|v| !v.is_empty() && v != "0");
            if !disabled && Kernel::Avx2.is_supported() { Kernel::Avx2 } else { Kernel::Portable }
        })
    }

    /// True when this CPU can run the kernel.
    #[must_use]
    pub fn is_supported(self) -> bool {
        match self {
            Kernel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 => false,
        }
    }
}

/// Deepest tree the traversal stack supports (the builder stays below it).
pub const MAX_DEPTH: usize = 128;

/// A BVH over all triangles and spheres of a scene.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// The binary tree collapsed to [`WIDTH`]-wide nodes, root first (none when empty).
    nodes: PageArray<WideNode>,
    /// The primitives, four to a block, in leaf order.
    blocks: PageArray<Block>,
    primitives: usize,
    depth: usize,
    options: BvhOptions,
    build_seconds: f64,
    /// The kernels that queries run; only ever a supported one.
    kernel: Kernel,
    /// Built with spatial splits: a primitive may be in several leaves (never twice in one).
    spatial: bool,
    /// [`Accel::intersect_batch`] traces packets of rays (`packet.rs`), not single rays.
    packets: bool,
}

impl Bvh {
    /// Builds the BVH over the valid primitives of `shapes` (invalid triangles and
    /// spheres, see [`crate::geom::TriangleMesh::is_valid_triangle`] and
    /// [`crate::geom::Sphere::is_valid`], are left out). Never fails: an empty
    /// scene gives an empty tree that every ray misses.
    #[must_use]
    pub fn build(shapes: &[Shape], options: &BvhOptions) -> Self {
        Self::build_spatial(shapes, options, &options.spatial)
    }

    /// [`Bvh::build`] with the given spatial splits (see [`SpatialSplits`]).
    #[must_use]
    pub fn build_spatial(shapes: &[Shape], options: &BvhOptions, spatial: &SpatialSplits) -> Self {
        let start = Instant::now();
        let options = BvhOptions {
            bins: options.bins.clamp(2, builder::MAX_BINS),
            max_leaf_size: options.max_leaf_size.clamp(1, 255),
            traversal_cost: if options.traversal_cost.is_finite() { options.traversal_cost.max(0.0) } else { 1.0 },
            spatial: *spatial,
        };
        let mut refs = builder::collect_refs(shapes);
        let primitives = refs.len();
        let split = spatial;
        let spatial = split.enabled();
        let tree = if spatial {
            let ctx = builder::Ctx::new(&options);
            let (tree, leaf_refs) = spatial::build_tree(refs, &ctx, shapes, split);
            refs = leaf_refs;
            tree
        } else {
            builder::build_tree(&mut refs, &options)
        };
        let mut nodes = wide::collapse(tree.root, &tree.pairs, options.traversal_cost);
        let tree_depth = tree.depth;
        drop(tree);
        let blocks = leaf::pack(shapes, &mut refs, &mut nodes, spatial);
        drop(refs);
        Bvh {
            nodes: PageArray::copy(&nodes, true),
            blocks,
            primitives,
            depth: tree_depth,
            options,
            build_seconds: start.elapsed().as_secs_f64(),
            kernel: Kernel::detect(),
            spatial,
            packets: false,
        }
    }

    /// The kernels that queries run (by default [`Kernel::detect`]'s).
    #[must_use]
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Makes queries run `kernel` if this CPU supports it; returns whether it does
    /// (if not, the kernel stays as it was).
    pub fn set_kernel(&mut self, kernel: Kernel) -> bool {
        let supported = kernel.is_supported();
        if supported {
            self.kernel = kernel;
        }
        supported
    }

    /// True when [`Accel::intersect_batch`] traces packets of [`PACKET`] consecutive
    /// rays, false (the default) when it traces each ray alone.
    #[must_use]
    pub fn packets(&self) -> bool {
        self.packets
    }

    /// Makes [`Accel::intersect_batch`] trace packets (`true`) or single rays; the
    /// hits are the same either way (see `packet.rs` for ties).
    pub fn set_packets(&mut self, on: bool) {
        self.packets = on;
    }

    /// True when nodes and blocks live in memory marked for transparent huge pages,
    /// as a build leaves a large tree on Linux (see `pages.rs`).
    #[must_use]
    pub fn huge_pages(&self) -> bool {
        self.nodes.is_huge() || self.blocks.is_huge()
    }

    /// Moves nodes and blocks to memory marked for huge pages (`true`, for arrays
    /// large enough) or to ordinary allocations (`false`), to compare the two; the
    /// tree and its results are unchanged.
    pub fn set_huge_pages(&mut self, on: bool) {
        self.nodes = PageArray::copy(&self.nodes, on);
        self.blocks = PageArray::copy(&self.blocks, on);
    }

    /// Number of primitives in the tree.
    #[must_use]
    pub fn primitives(&self) -> usize {
        self.primitives
    }

    /// Number of primitive blocks (each holds one to four primitives).
    #[must_use]
    pub fn block_count(&self) -> usize {
        self.blocks.len()
    }

    /// Number of wide nodes, the root included.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Length of the longest root-to-leaf path of the binary tree, in edges
    /// (the wide tree that traversal walks is no deeper).
    #[must_use]
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Bytes held: nodes and the primitive blocks (the build's references are freed).
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        size_of::<Bvh>() + self.nodes.bytes() + self.blocks.bytes()
    }
}

impl Accel for Bvh {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.closest_hit(ray)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.any_hit(ray)
    }

    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        if self.packets {
            self.closest_hit_packets(rays, hits);
        } else {
            self.closest_hit_each(rays, hits);
        }
    }

    fn intersect_each(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        self.closest_hit_each(rays, hits);
    }

    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool]) {
        self.any_hit_batch(rays, occluded);
    }

    fn info(&self) -> AccelInfo {
        AccelInfo {
            backend: Backend::Bvh,
            primitives: self.primitives,
            memory_bytes: self.memory_bytes(),
            build_seconds: self.build_seconds,
        }
    }
}
