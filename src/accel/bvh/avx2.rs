//! AVX2 kernels (x86-64 only), chosen at run time (see [`super::Kernel`]): the
//! slab test of all [`WIDTH`] = 8 children of a wide node in one 256-bit
//! operation per plane, and the watertight test of two 4-triangle [`Block`]s as
//! one 8-lane group.
//!
//! Both compute exactly what the portable kernels of [`super::traverse`] and
//! [`super::intersect`] compute, lane by lane, in the same order of operations:
//! subtract then multiply (no fused multiply-add, which would change the rounding
//! that the conservative slab test and the watertight test rely on), `max`/`min`
//! with the accumulated bound as the second operand (`vmaxps`/`vminps` return it
//! when the new distance is NaN, as SSE does), and the same f64 fallback for edge
//! functions that are exactly zero. The kernel tests check that both give
//! bit-identical hits.
//!
//! Every function here is compiled with `avx2,fma` enabled and may only run on a
//! CPU that has them; [`super::Kernel::detect`] checks that once.

use std::arch::x86_64::{
    __m128, __m256, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ, _CMP_NEQ_UQ, _mm256_and_ps,
    _mm256_andnot_ps, _mm256_blendv_ps, _mm256_castps256_ps128, _mm256_cmp_ps, _mm256_div_ps, _mm256_loadu_ps,
    _mm256_max_ps, _mm256_min_ps, _mm256_movemask_ps, _mm256_mul_ps, _mm256_or_ps, _mm256_set_m128, _mm256_set1_ps,
    _mm256_setzero_ps, _mm256_storeu_ps, _mm256_sub_ps,
};

use glam::Vec4;

use super::intersect::{Axis, Hits4, Watertight, Watertight4};
use super::node::{Block, WIDTH, WideNode};
use super::traverse::SLAB_SCALE;
use crate::geom::Ray;

/// Asks for the cache line holding `p` (SSE, part of x86-64's baseline, so any
/// kernel may call this). A hint only: any address is fine.
#[inline(always)]
pub(super) fn prefetch(p: *const u8) {
    use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
    // SAFETY: `prefetcht0` reads nothing architecturally and never faults, whatever
    // the address; SSE is always present on x86-64.
    unsafe { _mm_prefetch::<_MM_HINT_T0>(p.cast::<i8>()) }
}

/// The eight lanes of `x`.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) fn lanes(x: __m256) -> [f32; 8] {
    let mut out = [0.0; 8];
    // SAFETY: `out` is eight writable `f32`s, the 32 bytes `_mm256_storeu_ps` writes
    // (no alignment needed); the function runs with AVX enabled.
    unsafe { _mm256_storeu_ps(out.as_mut_ptr(), x) };
    out
}

/// The eight floats of `x`, as a vector.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) fn from_lanes(x: &[f32; 8]) -> __m256 {
    // SAFETY: `x` is eight readable `f32`s, the 32 bytes `_mm256_loadu_ps` reads (no
    // alignment needed); the function runs with AVX enabled.
    unsafe { _mm256_loadu_ps(x.as_ptr()) }
}

/// The per-ray constants of the 8-wide slab test (see `traverse::Slab`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Slab8 {
    o: [__m256; 3],
    inv_near: [__m256; 3],
    inv_far: [__m256; 3],
    /// Per axis, the plane of [`planes`] holding the near (entry) and the far (exit)
    /// sides of the children's boxes: `axis` (the minima) or `3 + axis` (the maxima),
    /// by the direction's sign. An index, not a sign: chosen by a sign, the planes took
    /// two compares and four conditional moves a node.
    near: [usize; 3],
    far: [usize; 3],
    t_min: __m256,
}

/// A wide node as eight planes of eight floats: the minima (planes 0–2, by axis),
/// the maxima (3–5), then the children and the leaf codes, whose bits the slab test
/// never reads. Any index masked to 0–7 is in bounds, so a plane picked by a ray's
/// index needs no bounds check.
#[inline]
fn planes(node: &WideNode) -> &[[f32; 8]; 8] {
    bytemuck::cast_ref(node)
}

// `planes` views the minima, then the maxima, at the offsets of those fields.
const _: () = assert!(size_of::<WideNode>() == size_of::<[[f32; 8]; 8]>());
const _: () = assert!(std::mem::offset_of!(WideNode, min) == 0);
const _: () = assert!(std::mem::offset_of!(WideNode, max) == 3 * size_of::<[f32; 8]>());

impl Slab8 {
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn new(ray: &Ray) -> Self {
        let inv = ray.d.recip();
        let (near, far) = (inv * SLAB_SCALE.0, inv * SLAB_SCALE.1);
        Slab8 {
            o: ray.o.to_array().map(|x| _mm256_set1_ps(x)),
            inv_near: near.to_array().map(|x| _mm256_set1_ps(x)),
            inv_far: far.to_array().map(|x| _mm256_set1_ps(x)),
            near: [0, 1, 2].map(|a| if inv[a] < 0.0 { 3 + a } else { a }),
            far: [0, 1, 2].map(|a| if inv[a] < 0.0 { a } else { 3 + a }),
            t_min: _mm256_set1_ps(ray.t_min),
        }
    }

    /// `traverse::Slab::enter` on all eight children at once: the hit mask and
    /// the entry distances.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) fn enter(&self, node: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        let mut lo = self.t_min;
        let mut hi = _mm256_set1_ps(t_max);
        let planes = planes(node);
        for a in 0..3 {
            let (near, far) = (&planes[self.near[a] & 7], &planes[self.far[a] & 7]);
            let tn = _mm256_mul_ps(_mm256_sub_ps(from_lanes(near), self.o[a]), self.inv_near[a]);
            let tf = _mm256_mul_ps(_mm256_sub_ps(from_lanes(far), self.o[a]), self.inv_far[a]);
            // NaN in the first operand returns the second: a NaN lane keeps its bound.
            lo = _mm256_max_ps(tn, lo);
            hi = _mm256_min_ps(tf, hi);
        }
        let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(lo, hi)) as u32;
        (mask, lanes(lo))
    }
}

/// The per-ray constants of the slab test for a packet of eight rays, one per lane
/// (see `packet.rs`): each lane computes what [`Slab8::enter`] computes for its ray
/// and one child, in the same order of operations.
#[derive(Clone, Copy, Debug)]
pub(super) struct SlabPacket8 {
    o: [__m256; 3],
    inv_near: [__m256; 3],
    inv_far: [__m256; 3],
    /// Per axis, the lanes whose direction is negative (all bits set), where the
    /// near plane is the box's max.
    neg: [__m256; 3],
    /// Per axis, bit `i` set when lane `i`'s direction is negative.
    pub(super) signs: [u32; 3],
    t_min: __m256,
}

impl SlabPacket8 {
    /// The constants of `ray(0)`, …, `ray(7)`.
    ///
    /// Gathered into plain arrays first, then loaded: built through `&dyn Fn` per
    /// lane, this took 2,250 instructions a packet whenever it was not inlined.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) fn new<'a>(ray: impl Fn(usize) -> &'a Ray) -> Self {
        let (sn, sf) = SLAB_SCALE;
        let (mut o, mut inv, mut near, mut far) = ([[0.0; 8]; 3], [[0.0; 8]; 3], [[0.0; 8]; 3], [[0.0; 8]; 3]);
        let mut t_min = [0.0; 8];
        for i in 0..8 {
            let r = ray(i);
            let d = r.d.recip();
            for a in 0..3 {
                o[a][i] = r.o[a];
                inv[a][i] = d[a];
                near[a][i] = d[a] * sn;
                far[a][i] = d[a] * sf;
            }
            t_min[i] = r.t_min;
        }
        let neg: [__m256; 3] = inv.map(|x| _mm256_cmp_ps::<_CMP_LT_OQ>(from_lanes(&x), _mm256_setzero_ps()));
        SlabPacket8 {
            o: o.map(|x| from_lanes(&x)),
            inv_near: near.map(|x| from_lanes(&x)),
            inv_far: far.map(|x| from_lanes(&x)),
            neg,
            signs: neg.map(|n| _mm256_movemask_ps(n) as u32),
            t_min: from_lanes(&t_min),
        }
    }

    /// Child `slot` of `node` against the eight rays, each within `[t_min, t_best]`:
    /// the lanes that hit its box, and their entry distances. With `shared` (the
    /// direction signs of the lanes that matter, bit `a` set: axis `a` negative) the
    /// planes are chosen once for all lanes, else a blend picks each lane's.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) fn enter(&self, node: &WideNode, slot: usize, t_best: __m256, shared: Option<u32>) -> (u32, __m256) {
        let mut lo = self.t_min;
        let mut hi = t_best;
        for a in 0..3 {
            let plane = |p: &[Vec4; 2]| _mm256_set1_ps(bytemuck::cast_ref::<[Vec4; 2], [f32; 8]>(p)[slot & 7]);
            let (min, max) = (plane(&node.min[a]), plane(&node.max[a]));
            let (near, far) = match shared {
                None => (_mm256_blendv_ps(min, max, self.neg[a]), _mm256_blendv_ps(max, min, self.neg[a])),
                Some(signs) if signs & (1 << a) != 0 => (max, min),
                Some(_) => (min, max),
            };
            let tn = _mm256_mul_ps(_mm256_sub_ps(near, self.o[a]), self.inv_near[a]);
            let tf = _mm256_mul_ps(_mm256_sub_ps(far, self.o[a]), self.inv_far[a]);
            lo = _mm256_max_ps(tn, lo);
            hi = _mm256_min_ps(tf, hi);
        }
        (_mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(lo, hi)) as u32, lo)
    }
}

/// The watertight test on eight triangles: two blocks side by side.
#[derive(Clone, Copy, Debug)]
pub(super) struct Watertight8 {
    kx: Axis,
    ky: Axis,
    kz: Axis,
    o: [__m256; 3],
    sx: __m256,
    sy: __m256,
    sz: __m256,
}

/// The lanes of two blocks that a ray hits (lanes 0–3: the first block, 4–7: the
/// second), with what a closest hit needs from them.
#[derive(Clone, Copy, Debug)]
pub(super) struct Hits8 {
    /// Bit `i` set when lane `i` is hit within the range.
    pub mask: u32,
    pub t: __m256,
    pub v: __m256,
    pub w: __m256,
    pub det: __m256,
}

impl Watertight8 {
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn new(wt: &Watertight) -> Self {
        let (kx, ky, kz, o, [sx, sy, sz]) = wt.parts();
        Watertight8 {
            kx,
            ky,
            kz,
            o: o.map(|x| _mm256_set1_ps(x)),
            sx: _mm256_set1_ps(sx),
            sy: _mm256_set1_ps(sy),
            sz: _mm256_set1_ps(sz),
        }
    }

    /// Intersects the triangles of one block within `[t_min, t_max]` with 4-lane
    /// operations: what [`Self::blocks`] gives in lanes 0–3 (it is
    /// `Watertight4::block`, on the low halves of these constants). For a leaf's odd
    /// block, which [`Self::blocks`] would test twice over, once in each half: on CPUs
    /// that run a 256-bit operation as two 128-bit ones (AMD's Zen 1) this is half
    /// the work.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) fn block(&self, block: &Block, t_min: f32, t_max: f32) -> Hits4 {
        let low = |x: __m256| Vec4::from(_mm256_castps256_ps128(x));
        let wt4 = Watertight4 {
            kx: self.kx,
            ky: self.ky,
            kz: self.kz,
            o: self.o.map(low),
            sx: low(self.sx),
            sy: low(self.sy),
            sz: low(self.sz),
        };
        wt4.block(block, t_min, t_max)
    }

    /// Intersects the triangles of blocks `lo` (lanes 0–3) and `hi` (lanes 4–7)
    /// within `[t_min, t_max]`, exactly as `Watertight4::block` does each.
    ///
    /// `CALLER` only makes one instance per call site (closest hit 0, any hit 1):
    /// LLVM inlines a function with a single call whatever its size, and does not
    /// inline this one otherwise.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) fn blocks<const CALLER: u8>(&self, lo: &Block, hi: &Block, t_min: f32, t_max: f32) -> Hits8 {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let pair = |k: usize, axis: Axis| -> __m256 {
            let (l, h): (__m128, __m128) = (axis.of(&lo.v[k]).into(), axis.of(&hi.v[k]).into());
            _mm256_set_m128(h, l)
        };
        let sub = |x, y| _mm256_sub_ps(x, y);
        let mul = |x, y| _mm256_mul_ps(x, y);
        let rel = |k: usize| [sub(pair(k, kx), self.o[0]), sub(pair(k, ky), self.o[1]), sub(pair(k, kz), self.o[2])];
        let (a, b, c) = (rel(0), rel(1), rel(2));
        let (ax, ay) = (sub(a[0], mul(self.sx, a[2])), sub(a[1], mul(self.sy, a[2])));
        let (bx, by) = (sub(b[0], mul(self.sx, b[2])), sub(b[1], mul(self.sy, b[2])));
        let (cx, cy) = (sub(c[0], mul(self.sx, c[2])), sub(c[1], mul(self.sy, c[2])));
        let mut u = sub(mul(cx, by), mul(cy, bx));
        let mut v = sub(mul(ax, cy), mul(ay, cx));
        let mut w = sub(mul(bx, ay), mul(by, ax));
        let zero = _mm256_setzero_ps();
        let exact = _mm256_or_ps(
            _mm256_or_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(u, zero), _mm256_cmp_ps::<_CMP_EQ_OQ>(v, zero)),
            _mm256_cmp_ps::<_CMP_EQ_OQ>(w, zero),
        );
        let m = _mm256_movemask_ps(exact);
        if m != 0 {
            (u, v, w) = exact_edges(m as u32, [ax, ay, bx, by, cx, cy], [u, v, w]);
        }
        let any = |p: [__m256; 3]| _mm256_or_ps(_mm256_or_ps(p[0], p[1]), p[2]);
        let negative = any([u, v, w].map(|x| _mm256_cmp_ps::<_CMP_LT_OQ>(x, zero)));
        let positive = any([u, v, w].map(|x| _mm256_cmp_ps::<_CMP_GT_OQ>(x, zero)));
        let det = add3(u, v, w);
        let dot = add3(mul(u, a[2]), mul(v, b[2]), mul(w, c[2]));
        let t = _mm256_div_ps(mul(self.sz, dot), det);
        let inside = _mm256_andnot_ps(_mm256_and_ps(negative, positive), _mm256_cmp_ps::<_CMP_NEQ_UQ>(det, zero));
        let range = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GE_OQ>(t, _mm256_set1_ps(t_min)),
            _mm256_cmp_ps::<_CMP_LE_OQ>(t, _mm256_set1_ps(t_max)),
        );
        let mask = _mm256_movemask_ps(_mm256_and_ps(inside, range)) as u32;
        Hits8 { mask, t, v, w, det }
    }
}

/// The edge functions `uvw` with the lanes of `mask` recomputed from the sheared
/// vertices `[ax, ay, bx, by, cx, cy]` in f64, as in the one-triangle test (rare:
/// out of line so that the common path stays small).
#[target_feature(enable = "avx2,fma")]
#[cold]
#[inline(never)]
fn exact_edges(mask: u32, sheared: [__m256; 6], uvw: [__m256; 3]) -> (__m256, __m256, __m256) {
    let [ax, ay, bx, by, cx, cy] = sheared.map(|x| lanes(x).map(f64::from));
    let [mut ua, mut va, mut wa] = uvw.map(|x| lanes(x));
    for i in (0..8).filter(|i| mask & (1 << i) != 0) {
        ua[i] = (cx[i] * by[i] - cy[i] * bx[i]) as f32;
        va[i] = (ax[i] * cy[i] - ay[i] * cx[i]) as f32;
        wa[i] = (bx[i] * ay[i] - by[i] * ax[i]) as f32;
    }
    (from_lanes(&ua), from_lanes(&va), from_lanes(&wa))
}

/// `(x + y) + z`, the order of the portable kernel.
#[target_feature(enable = "avx2,fma")]
#[inline]
fn add3(x: __m256, y: __m256, z: __m256) -> __m256 {
    use std::arch::x86_64::_mm256_add_ps;
    _mm256_add_ps(_mm256_add_ps(x, y), z)
}
