//! Ray packets: `rtcIntersect4/8/16` for coherent rays (camera rays of a tile) and
//! `rtcOccluded4/8/16` for coherent shadow rays (a shading point's rays toward one
//! light).

use glam::Vec3;

#[cfg(embree4)]
use super::intersect_arguments;
#[cfg(embree3)]
use super::intersect_context;
use super::{EmbreeAccel, sys, to_hit};
use crate::accel::Hit;
use crate::geom::{Ray, shadow_t_max};

/// Lane `$i` of the SoA packet ray `$r` set to `$ray`, its range ending at `$tfar`, every
/// mask bit on.
macro_rules! set_lane {
    ($r:expr, $i:expr, $ray:expr, $tfar:expr) => {
        ($r.org_x[$i], $r.org_y[$i], $r.org_z[$i]) = ($ray.o.x, $ray.o.y, $ray.o.z);
        ($r.dir_x[$i], $r.dir_y[$i], $r.dir_z[$i]) = ($ray.d.x, $ray.d.y, $ray.d.z);
        ($r.tnear[$i], $r.tfar[$i], $r.mask[$i]) = ($ray.t_min, $tfar, u32::MAX);
    };
}

/// Packet queries of width `$n` over `rtcIntersect$n` with `RTCRayHit$n`.
macro_rules! packet_intersect {
    ($name:ident, $lanes:ident, $n:literal, $rayhit:ident, $valid:ident, $call:ident) => {
        #[repr(C, align(64))]
        #[derive(Default)]
        struct $valid([i32; $n]);

        impl EmbreeAccel {
            /// Intersects up to `$n` rays as one packet (rays Embree must not see,
            /// [`EmbreeAccel::answers`], are masked off).
            pub(super) fn $name(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
                self.$lanes(rays, hits, |r| self.answers(r));
            }

            /// [`Self::$name`] with the lanes `active` accepts (tests probe Embree's own
            /// validity check with every lane on).
            pub(super) fn $lanes(&self, rays: &[Ray], hits: &mut [Option<Hit>], active: impl Fn(&Ray) -> bool) {
                debug_assert!(rays.len() <= $n && rays.len() == hits.len());
                let mut valid = $valid::default();
                let mut packet = sys::$rayhit::default();
                {
                    let (r, h) = (&mut packet.ray, &mut packet.hit);
                    for (i, ray) in rays.iter().enumerate() {
                        if !active(ray) {
                            continue;
                        }
                        valid.0[i] = -1;
                        set_lane!(r, i, ray, ray.t_max);
                        h.geomID[i] = sys::RTC_INVALID_GEOMETRY_ID;
                        h.instID[0][i] = sys::RTC_INVALID_GEOMETRY_ID;
                    }
                }
                #[cfg(embree3)]
                {
                    let mut context = intersect_context(true);
                    // SAFETY: the scene is committed; `valid` is aligned as the packet
                    // needs, and `packet`/`context` are valid for the call.
                    unsafe { sys::$call(valid.0.as_ptr(), self.scene.raw, &mut context, &mut packet) };
                }
                #[cfg(embree4)]
                {
                    let mut args = intersect_arguments(true);
                    // SAFETY: as above, with Embree 4's argument order.
                    unsafe { sys::$call(valid.0.as_ptr(), self.scene.raw, &mut packet, &mut args) };
                }
                let (r, h) = (&packet.ray, &packet.hit);
                for (i, out) in hits.iter_mut().enumerate() {
                    *out = (valid.0[i] != 0 && h.geomID[i] != sys::RTC_INVALID_GEOMETRY_ID).then(|| {
                        let ng = Vec3::new(h.Ng_x[i], h.Ng_y[i], h.Ng_z[i]);
                        self.placed(to_hit(r.tfar[i], h.u[i], h.v[i], ng, h.geomID[i], h.primID[i]), h.instID[0][i])
                    });
                }
            }
        }
    };
}

/// Packet occlusion of width `$n` over `rtcOccluded$n` with `RTCRay$n`, the
/// counterpart of `occluded1`: each lane's range ends at `shadow_t_max(t_max)`, and a
/// lane is occluded when Embree sets its `tfar` to −∞.
macro_rules! packet_occluded {
    ($name:ident, $lanes:ident, $n:literal, $ray:ident, $valid:ident, $call:ident) => {
        impl EmbreeAccel {
            /// Occlusion of up to `$n` rays as one packet (rays Embree must not see,
            /// [`EmbreeAccel::answers`], are masked off and not occluded).
            pub(super) fn $name(&self, rays: &[Ray], occluded: &mut [bool]) {
                self.$lanes(rays, occluded, |r| self.answers(r));
            }

            /// [`Self::$name`] with the lanes `active` accepts (tests probe Embree's own
            /// validity check with every lane on).
            pub(super) fn $lanes(&self, rays: &[Ray], occluded: &mut [bool], active: impl Fn(&Ray) -> bool) {
                debug_assert!(rays.len() <= $n && rays.len() == occluded.len());
                let mut valid = $valid::default();
                let mut r = sys::$ray::default();
                for (i, ray) in rays.iter().enumerate() {
                    if !active(ray) {
                        continue;
                    }
                    valid.0[i] = -1;
                    set_lane!(r, i, ray, shadow_t_max(ray.t_max));
                }
                #[cfg(embree3)]
                {
                    let mut context = intersect_context(true);
                    // SAFETY: the scene is committed; `valid` is aligned as the packet
                    // needs, and `r`/`context` are valid for the call.
                    unsafe { sys::$call(valid.0.as_ptr(), self.scene.raw, &mut context, &mut r) };
                }
                #[cfg(embree4)]
                {
                    let mut args = sys::RTCOccludedArguments {
                        flags: sys::RTC_RAY_QUERY_FLAG_COHERENT,
                        feature_mask: sys::RTC_FEATURE_FLAG_ALL,
                        ..Default::default()
                    };
                    // SAFETY: as above, with Embree 4's argument order.
                    unsafe { sys::$call(valid.0.as_ptr(), self.scene.raw, &mut r, &mut args) };
                }
                for (i, out) in occluded.iter_mut().enumerate() {
                    *out = valid.0[i] != 0 && r.tfar[i] == f32::NEG_INFINITY;
                }
            }
        }
    };
}

packet_intersect!(intersect4, intersect4_lanes, 4, RTCRayHit4, Valid4, rtcIntersect4);
packet_intersect!(intersect8, intersect8_lanes, 8, RTCRayHit8, Valid8, rtcIntersect8);
packet_intersect!(intersect16, intersect16_lanes, 16, RTCRayHit16, Valid16, rtcIntersect16);

packet_occluded!(occluded4, occluded4_lanes, 4, RTCRay4, Valid4, rtcOccluded4);
packet_occluded!(occluded8, occluded8_lanes, 8, RTCRay8, Valid8, rtcOccluded8);
packet_occluded!(occluded16, occluded16_lanes, 16, RTCRay16, Valid16, rtcOccluded16);
