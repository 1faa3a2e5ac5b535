//! Spheres as Embree user geometry: Embree's BVH over their boxes, and at each leaf our
//! BVH's own sphere test ([`crate::accel::bvh::sphere_hit`]) through callbacks.
//!
//! Embree's built-in spheres (`RTC_GEOMETRY_TYPE_SPHERE_POINT`) go through its point
//! and curve kernels, built for millions of points: on the lecture's spheres (three
//! spheres on an 800-triangle floor, 128² at 16 spp) those three spheres cost Embree
//! 339 instructions per camera ray and 543 per reflected or refracted ray, against 143
//! per camera ray for the floor alone. A callback that runs one robust sphere test
//! costs far less. It is also the test our BVH runs, so both backends hit spheres at
//! the same `t` with the same normal.
//!
//! The rays reach the callbacks as Embree's `RTCRayHitN`/`RTCRayN`: `N` lanes (1 for
//! `rtcIntersect1`, 4, 8 or 16 for packets), stored field by field, each field `N`
//! floats (`rtcore_ray.h`: org_x, org_y, org_z, tnear, dir_x, dir_y, dir_z, time, tfar,
//! mask, id, flags, then the hit's Ng_x, Ng_y, Ng_z, u, v, primID, geomID, instID).

use std::ffi::c_void;
use std::sync::Arc;

use glam::Vec3;

use super::sys;
use crate::accel::bvh::{sphere_hit, sphere_offset};
use crate::geom::Sphere;

/// Float index of each field in an `RTCRayHitN` (times `N`, plus the lane).
const ORG: usize = 0;
const TNEAR: usize = 3;
const DIR: usize = 4;
const TFAR: usize = 8;
const NG: usize = 12;
const U: usize = 15;
const V: usize = 16;
const PRIM_ID: usize = 17;
const GEOM_ID: usize = 18;
const INST_ID: usize = 19;

/// Makes `geom` (a new `RTC_GEOMETRY_TYPE_USER` geometry) the spheres of `spheres`,
/// which must outlive every scene `geom` is attached to (the accelerator holds the
/// `Arc`). Invalid spheres get no box, so Embree's builder skips them, and the
/// callbacks never hit them either.
pub(super) fn set_up(geom: sys::RTCGeometry, spheres: &Arc<Vec<Sphere>>) {
    let count = u32::try_from(spheres.len()).unwrap_or(u32::MAX);
    // SAFETY: `geom` is a live user geometry; the user pointer is the `Vec`'s, which
    // the accelerator keeps alive (and unmoved: it is behind an `Arc`) for as long
    // as its scenes; the callbacks have the signatures Embree expects.
    unsafe {
        sys::rtcSetGeometryUserPrimitiveCount(geom, count);
        sys::rtcSetGeometryUserData(geom, Arc::as_ptr(spheres).cast_mut().cast::<c_void>());
        sys::rtcSetGeometryBoundsFunction(geom, Some(bounds), std::ptr::null_mut());
        sys::rtcSetGeometryIntersectFunction(geom, Some(intersect));
        sys::rtcSetGeometryOccludedFunction(geom, Some(occluded));
    }
}

/// The sphere `prim` of the geometry whose user pointer is `user`, if it is valid.
///
/// # Safety
/// `user` must be the pointer [`set_up`] gave Embree, its `Vec` alive.
#[inline(always)]
unsafe fn sphere(user: *mut c_void, prim: u32) -> Option<Sphere> {
    // SAFETY: by the caller, `user` points to the live `Vec<Sphere>` of `set_up`.
    let spheres = unsafe { &*user.cast::<Vec<Sphere>>() };
    spheres.get(prim as usize).copied().filter(Sphere::is_valid)
}

/// Embree's bounds callback: the sphere's box, or NaN (no box) for an invalid sphere.
unsafe extern "C" fn bounds(args: *const sys::RTCBoundsFunctionArguments) {
    // SAFETY: Embree passes valid arguments, with our user pointer and a box to fill.
    let args = unsafe { &*args };
    // SAFETY: the user pointer is `set_up`'s.
    let (lo, hi) = match unsafe { sphere(args.geometryUserPtr, args.primID) } {
        Some(s) => {
            let b = s.bounds();
            (b.min, b.max)
        }
        None => (Vec3::NAN, Vec3::NAN),
    };
    let out = sys::RTCBounds {
        lower_x: lo.x,
        lower_y: lo.y,
        lower_z: lo.z,
        align0: 0.0,
        upper_x: hi.x,
        upper_y: hi.y,
        upper_z: hi.z,
        align1: 0.0,
    };
    // SAFETY: `bounds_o` points to a writable `RTCBounds` (Embree's contract).
    unsafe { args.bounds_o.write(out) };
}

/// Calls `hit(lane, n, o, d, t)` for each active lane of the `n`-lane ray fields at `f`
/// whose range `[tnear, tfar]` meets sphere `s`, with its origin, direction and the
/// sphere test's root: the loop both callbacks share. Each packet width Embree uses
/// (1, 4, 8, 16) gets its own copy of the loop, with `n` a constant: with `n` known
/// only at run time, a single ray's callback ran 230 instructions, most of them
/// indexing and the loop (lecture spheres, 128² at 16 spp).
///
/// # Safety
/// `valid` must hold `n` ints and `f` point to an `RTCRayN` of `n` lanes (the ray
/// part of an `RTCRayHitN` too).
#[inline(always)]
unsafe fn each_hit(
    valid: *const i32,
    f: *const f32,
    n: usize,
    s: &Sphere,
    mut hit: impl FnMut(usize, usize, Vec3, Vec3, f32),
) {
    // SAFETY: passed on from the caller, each arm with the same `n`.
    unsafe {
        match n {
            1 => lanes(valid, f, 1, s, &mut hit),
            4 => lanes(valid, f, 4, s, &mut hit),
            8 => lanes(valid, f, 8, s, &mut hit),
            16 => lanes(valid, f, 16, s, &mut hit),
            _ => lanes(valid, f, n, s, &mut hit),
        }
    }
}

/// [`each_hit`]'s loop, inlined into each of its arms.
///
/// # Safety
/// As for [`each_hit`].
#[inline(always)]
unsafe fn lanes(
    valid: *const i32,
    f: *const f32,
    n: usize,
    s: &Sphere,
    hit: &mut impl FnMut(usize, usize, Vec3, Vec3, f32),
) {
    for lane in 0..n {
        // SAFETY: by the caller, `valid` has `n` entries; −1 marks an active lane.
        if unsafe { valid.add(lane).read() } != -1 {
            continue;
        }
        // SAFETY: by the caller, every field index below is within the `12·n` floats.
        let get = |k: usize| unsafe { f.add(k * n + lane).read() };
        let o = Vec3::new(get(ORG), get(ORG + 1), get(ORG + 2));
        let d = Vec3::new(get(DIR), get(DIR + 1), get(DIR + 2));
        if let Some(t) = sphere_hit(o, d, d.dot(d), s.center, s.radius, get(TNEAR), get(TFAR)) {
            hit(lane, n, o, d, t);
        }
    }
}

/// Embree's intersect callback: the sphere's first root within each active lane's
/// range shortens its `tfar`, and the lane's hit is set to it (the normal from the
/// center, unnormalized like Embree's own; `u = v = 0`, as our BVH gives).
unsafe extern "C" fn intersect(args: *const sys::RTCIntersectFunctionNArguments) {
    // SAFETY: Embree passes valid arguments: `valid` has `N` ints, `rayhit` is an
    // `RTCRayHitN` of `N` lanes, `context` is the query's.
    let args = unsafe { &*args };
    // SAFETY: the user pointer is `set_up`'s.
    let Some(s) = (unsafe { sphere(args.geometryUserPtr, args.primID) }) else { return };
    let n = args.N as usize;
    let f = args.rayhit.cast::<f32>();
    // SAFETY: `context` is live for the call.
    let inst = unsafe { (*args.context).instID[0] };
    let write = |lane: usize, n: usize, o: Vec3, d: Vec3, t: f32| {
        let ng = sphere_offset(o, d, t, s.center);
        let put = |k: usize, x: f32| {
            // SAFETY: every index is within the `20·n` floats of the `RTCRayHitN`.
            unsafe { f.add(k * n + lane).write(x) }
        };
        put(TFAR, t);
        put(NG, ng.x);
        put(NG + 1, ng.y);
        put(NG + 2, ng.z);
        put(U, 0.0);
        put(V, 0.0);
        put(PRIM_ID, f32::from_bits(args.primID));
        put(GEOM_ID, f32::from_bits(args.geomID));
        put(INST_ID, f32::from_bits(inst));
    };
    // SAFETY: `valid` and `rayhit` are as `each_hit` needs (the ray part comes first).
    unsafe { each_hit(args.valid, f, n, &s, write) };
}

/// Embree's occluded callback: an active lane whose range meets the sphere is marked
/// occluded (`tfar = −∞`).
unsafe extern "C" fn occluded(args: *const sys::RTCOccludedFunctionNArguments) {
    // SAFETY: as in `intersect`, with `ray` an `RTCRayN` of `N` lanes.
    let args = unsafe { &*args };
    // SAFETY: the user pointer is `set_up`'s.
    let Some(s) = (unsafe { sphere(args.geometryUserPtr, args.primID) }) else { return };
    let n = args.N as usize;
    let f = args.ray.cast::<f32>();
    let block = |lane: usize, n: usize, _: Vec3, _: Vec3, _: f32| {
        // SAFETY: `tfar` of lane `lane` is within the ray's floats.
        unsafe { f.add(TFAR * n + lane).write(f32::NEG_INFINITY) };
    };
    // SAFETY: `valid` and `ray` are as `each_hit` needs.
    unsafe { each_hit(args.valid, f, n, &s, block) };
}
