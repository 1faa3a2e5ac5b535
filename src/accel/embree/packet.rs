//! Ray packets: `rtcIntersect4/8/16` for coherent rays (camera rays of a tile).

use glam::Vec3;

#[cfg(embree4)]
use super::intersect_arguments;
#[cfg(embree3)]
use super::intersect_context;
use super::{EmbreeAccel, sys, to_hit};
use crate::accel::Hit;
use crate::geom::Ray;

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
                        (r.org_x[i], r.org_y[i], r.org_z[i]) = (ray.o.x, ray.o.y, ray.o.z);
                        (r.dir_x[i], r.dir_y[i], r.dir_z[i]) = (ray.d.x, ray.d.y, ray.d.z);
                        (r.tnear[i], r.tfar[i], r.mask[i]) = (ray.t_min, ray.t_max, u32::MAX);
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

packet_intersect!(intersect4, intersect4_lanes, 4, RTCRayHit4, Valid4, rtcIntersect4);
packet_intersect!(intersect8, intersect8_lanes, 8, RTCRayHit8, Valid8, rtcIntersect8);
packet_intersect!(intersect16, intersect16_lanes, 16, RTCRayHit16, Valid16, rtcIntersect16);
