//! Embree's hits, read back into ours.

use glam::Vec3;

use super::sys;
use crate::accel::Hit;

/// An `RTCHit` with no hit: the geometry, primitive and instance ids invalid.
pub(super) fn empty_hit() -> sys::RTCHit {
    let mut hit = sys::RTCHit {
        geomID: sys::RTC_INVALID_GEOMETRY_ID,
        primID: sys::RTC_INVALID_GEOMETRY_ID,
        ..Default::default()
    };
    hit.instID = [sys::RTC_INVALID_GEOMETRY_ID; sys::RTC_MAX_INSTANCE_LEVEL_COUNT as usize];
    hit
}

/// Our [`Hit`] from Embree's. Embree's unnormalized triangle `Ng` already points along
/// `(p1 − p0) × (p2 − p0)` (pinned by a unit test in `tests.rs`); it is normalized here, as
/// [`crate::geom::triangle_normal`] does, without overflow for huge triangles.
pub(super) fn to_hit(t: f32, u: f32, v: f32, ng: Vec3, geom_id: u32, prim_id: u32) -> Hit {
    Hit { t, u, v, ng: crate::geom::normalize_robust(ng), geom_id, prim_id }
}

/// A float of the hit Embree has just written, read on its own.
///
/// Embree's single-ray epilogue stores the hit field by field (4-byte stores), and a
/// wider load spanning two of them (the compiler merges `Ng_x` and `Ng_y`, `u` and
/// `v` into 8-byte loads) cannot be forwarded from the stores still in flight: it
/// waits for them to retire, as the ray's loads did before `rtc_ray`. One 4-byte
/// load per field is forwarded from its own store.
#[inline(always)]
pub(super) fn read_stored(field: &f32) -> f32 {
    // SAFETY: `field` is a reference, so the pointer is valid, aligned and points to an
    // initialized f32; a volatile read is only kept from being merged with its
    // neighbours.
    unsafe { std::ptr::read_volatile(field) }
}
