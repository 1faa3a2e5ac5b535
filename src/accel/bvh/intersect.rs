//! Ray/primitive tests.
//!
//! * Triangles: S. Woop, C. Benthin, I. Wald, "Watertight Ray/Triangle
//!   Intersection", Journal of Computer Graphics Techniques 2(1), 2013. The
//!   vertices are translated to the ray origin, permuted so the ray's largest
//!   direction component is z, and sheared so the ray becomes the +z axis; the
//!   2D edge functions then decide the hit, recomputed in `f64` when one is exactly
//!   zero. Neighbouring triangles compute a shared edge's function from the same
//!   transformed vertices, so a ray through the edge hits at least one of them.
//! * Spheres: E. Haines, J. Günther, T. Akenine-Möller, "Precision Improvements
//!   for Ray/Sphere Intersection", Ray Tracing Gems, ch. 7, 2019: the
//!   discriminant from the ray's distance to the center (no `b² − 4ac`
//!   cancellation) and the roots from the stable quadratic formula.

use glam::{BVec4A, Vec3, Vec4};

use super::node::Block;

/// A coordinate axis, so that per-ray axis choices index arrays without bounds checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(super) enum Axis {
    X = 0,
    Y = 1,
    Z = 2,
}

impl Axis {
    /// Component `self` of `v`: an indexed load, without a branch or a bounds
    /// check (the discriminant is known to be below 3). A `match` here compiles to
    /// a compare-and-branch per load, which costs the triangle tests a fifth of
    /// their instructions.
    #[inline(always)]
    pub(super) fn of<T: Copy>(self, v: &[T; 3]) -> T {
        v[self as usize]
    }

    fn next(self) -> Axis {
        match self {
            Axis::X => Axis::Y,
            Axis::Y => Axis::Z,
            Axis::Z => Axis::X,
        }
    }
}

/// The per-ray part of the watertight triangle test: axis permutation and shear.
#[derive(Clone, Copy, Debug)]
pub(super) struct Watertight {
    kx: Axis,
    ky: Axis,
    kz: Axis,
    /// The origin, permuted: `(o[kx], o[ky], o[kz])`.
    o: [f32; 3],
    sx: f32,
    sy: f32,
    sz: f32,
}

impl Watertight {
    /// Sets the test up for a ray with origin `o` and non-zero direction `d`.
    pub(super) fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            Axis::X
        } else if a.y >= a.z {
            Axis::Y
        } else {
            Axis::Z
        };
        let mut kx = kz.next();
        let mut ky = kx.next();
        let d = d.to_array();
        let dz = kz.of(&d);
        if dz < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let o = o.to_array();
        Watertight {
            kx,
            ky,
            kz,
            o: [kx.of(&o), ky.of(&o), kz.of(&o)],
            sx: kx.of(&d) / dz,
            sy: ky.of(&d) / dz,
            sz: 1.0 / dz,
        }
    }

    /// The axis permutation `(kx, ky, kz)`, the permuted origin and the shear `(sx, sy, sz)`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(super) fn parts(&self) -> (Axis, Axis, Axis, [f32; 3], [f32; 3]) {
        (self.kx, self.ky, self.kz, self.o, [self.sx, self.sy, self.sz])
    }

    /// Intersects the triangle `p` (no culling). Returns `(t, u, v)` with
    /// `t_min ≤ t ≤ t_max` and the hit at `(1 − u − v)·p0 + u·p1 + v·p2`.
    /// (The reference for [`Watertight4`], which traversal uses.)
    #[cfg(test)]
    pub(super) fn triangle(&self, p: &[[f32; 3]; 3], t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        // Vertices relative to the origin, permuted.
        let a = [kx.of(&p[0]) - self.o[0], ky.of(&p[0]) - self.o[1], kz.of(&p[0]) - self.o[2]];
        let b = [kx.of(&p[1]) - self.o[0], ky.of(&p[1]) - self.o[1], kz.of(&p[1]) - self.o[2]];
        let c = [kx.of(&p[2]) - self.o[0], ky.of(&p[2]) - self.o[1], kz.of(&p[2]) - self.o[2]];
        // Sheared so the ray runs along +z.
        let (ax, ay) = (a[0] - self.sx * a[2], a[1] - self.sy * a[2]);
        let (bx, by) = (b[0] - self.sx * b[2], b[1] - self.sy * b[2]);
        let (cx, cy) = (c[0] - self.sx * c[2], c[1] - self.sy * c[2]);
        // Scaled barycentrics: the edge functions opposite each vertex.
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // On an edge or vertex in single precision: decide exactly. Products of
            // two floats are exact in f64, so only the difference rounds.
            let f = |x: f32| f64::from(x);
            u = (f(cx) * f(by) - f(cy) * f(bx)) as f32;
            v = (f(ax) * f(cy) - f(ay) * f(cx)) as f32;
            w = (f(bx) * f(ay) - f(by) * f(ax)) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = self.sz * (u * a[2] + v * b[2] + w * c[2]);
        let t = t_scaled / det;
        if !(t >= t_min && t <= t_max) {
            return None;
        }
        Some((t, v / det, w / det))
    }
}

/// The watertight test of [`Watertight`] on four triangles at once: the same
/// operations in the same order lane by lane, so each lane's result is exactly the
/// one-triangle test's (Rust contracts no multiply-add on its own).
#[derive(Clone, Copy, Debug)]
pub(super) struct Watertight4 {
    pub(super) kx: Axis,
    pub(super) ky: Axis,
    pub(super) kz: Axis,
    pub(super) o: [Vec4; 3],
    pub(super) sx: Vec4,
    pub(super) sy: Vec4,
    pub(super) sz: Vec4,
}

/// The lanes of a block that a ray hits, with what a closest hit needs from them.
#[derive(Clone, Copy, Debug)]
pub(super) struct Hits4 {
    /// Bit `i` set when lane `i` is hit within the range.
    pub mask: u32,
    /// Hit distances (meaningful where `mask` is set).
    pub t: Vec4,
    /// Scaled barycentrics of vertices 1 and 2 and their determinant.
    pub v: Vec4,
    pub w: Vec4,
    pub det: Vec4,
}

impl Watertight4 {
    pub(super) fn new(wt: &Watertight) -> Self {
        Watertight4 {
            kx: wt.kx,
            ky: wt.ky,
            kz: wt.kz,
            o: wt.o.map(Vec4::splat),
            sx: Vec4::splat(wt.sx),
            sy: Vec4::splat(wt.sy),
            sz: Vec4::splat(wt.sz),
        }
    }

    /// Intersects the four triangles of `block` (no culling) within `[t_min, t_max]`.
    #[inline(always)]
    pub(super) fn block(&self, block: &Block, t_min: f32, t_max: f32) -> Hits4 {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let [p0, p1, p2] = &block.v;
        let a = [kx.of(p0) - self.o[0], ky.of(p0) - self.o[1], kz.of(p0) - self.o[2]];
        let b = [kx.of(p1) - self.o[0], ky.of(p1) - self.o[1], kz.of(p1) - self.o[2]];
        let c = [kx.of(p2) - self.o[0], ky.of(p2) - self.o[1], kz.of(p2) - self.o[2]];
        let (ax, ay) = (a[0] - self.sx * a[2], a[1] - self.sy * a[2]);
        let (bx, by) = (b[0] - self.sx * b[2], b[1] - self.sy * b[2]);
        let (cx, cy) = (c[0] - self.sx * c[2], c[1] - self.sy * c[2]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let exact = u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero);
        if exact.any() {
            // The lanes on an edge or vertex, decided in f64 as in the one-triangle test.
            let m = exact.bitmask();
            let [ax, ay, bx, by, cx, cy] = [ax, ay, bx, by, cx, cy].map(|x| x.to_array().map(f64::from));
            let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
            for i in (0..4).filter(|i| m & (1 << i) != 0) {
                ua[i] = (cx[i] * by[i] - cy[i] * bx[i]) as f32;
                va[i] = (ax[i] * cy[i] - ay[i] * cx[i]) as f32;
                wa[i] = (bx[i] * ay[i] - by[i] * ax[i]) as f32;
            }
            (u, v, w) = (Vec4::from_array(ua), Vec4::from_array(va), Vec4::from_array(wa));
        }
        let negative = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
        let positive = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
        let det = u + v + w;
        let t = (self.sz * (u * a[2] + v * b[2] + w * c[2])) / det;
        let inside: BVec4A = !(negative & positive) & det.cmpne(zero);
        let ok = inside & t.cmpge(Vec4::splat(t_min)) & t.cmple(Vec4::splat(t_max));
        Hits4 { mask: ok.bitmask(), t, v, w, det }
    }
}

/// Intersects the sphere (`center`, `radius`) with the ray `o + t·d`, where
/// `dd = d·d`. Returns the first root with `t_min ≤ t ≤ t_max`: the entry point
/// from outside, the exit point from inside.
#[inline]
pub(crate) fn sphere(o: Vec3, d: Vec3, dd: f32, center: Vec3, radius: f32, t_min: f32, t_max: f32) -> Option<f32> {
    // |f + t·d|² = r² with f = o − center: dd·t² − 2·b·t + c = 0.
    let f = o - center;
    let b = -f.dot(d);
    let r2 = radius * radius;
    // b² − dd·c = dd·(r² − |l|²), l the offset of the center from the ray's line
    // (Ray Tracing Gems, eq. 7.5): no cancellation when the origin is far away.
    let l = f + (b / dd) * d;
    let disc = dd * (r2 - l.dot(l));
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let c = f.dot(f) - r2;
    let q = b + disc.sqrt().copysign(b);
    let (t0, t1) = (c / q, q / dd);
    let (near, far) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    if near >= t_min && near <= t_max {
        Some(near)
    } else if far >= t_min && far <= t_max {
        Some(far)
    } else {
        None
    }
}

/// The outward unit normal of a sphere at the hit `o + t·d`, computed relative to
/// the center (`o − center + t·d`) to keep precision for small, distant spheres.
#[inline]
pub(super) fn sphere_normal(o: Vec3, d: Vec3, t: f32, center: Vec3) -> Vec3 {
    sphere_offset(o, d, t, center).normalize_or_zero()
}

/// The hit `o + t·d` relative to the sphere's center, `(o − center) + t·d`: the
/// unnormalized normal of [`sphere_normal`], which Embree's user-geometry spheres
/// report (and the wrapper normalizes), so that both backends give the same bits.
#[inline]
pub(crate) fn sphere_offset(o: Vec3, d: Vec3, t: f32, center: Vec3) -> Vec3 {
    (o - center) + t * d
}
