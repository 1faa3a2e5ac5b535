//! Unit tests of the Embree backend against our conventions.

use std::sync::Arc;

use super::*;
use crate::geom::float::{assert_ulps, assert_vec_ulps};
use crate::geom::{Sphere, TriangleMesh};

/// How far Embree's t may be from the exact t on these small, axis-aligned cases:
/// its SSE, AVX, AVX2 and AVX-512 kernels round t = T/den differently (a reciprocal
/// refined by one Newton step, or FMA or not), each within a few ulps.
const T_ULPS: u32 = 4;

fn one_triangle() -> Vec<Shape> {
    let mesh = TriangleMesh::new(
        vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
        vec![[0, 1, 2]],
    );
    vec![Shape::Triangles(Arc::new(mesh))]
}

#[test]
fn triangle_hit_matches_our_conventions() {
    let accel = EmbreeAccel::build(&one_triangle(), &AccelOptions::default()).unwrap();
    let hit = accel.intersect(&Ray::new(Vec3::new(0.25, 0.5, 1.0), Vec3::new(0.0, 0.0, -1.0))).unwrap();
    // Embree's kernels per ISA order their operations differently (AVX2 returns
    // 0.99999994 where AVX-512 returns 1.0): t within a few ulps, not bit for bit.
    assert_ulps(hit.t, 1.0, T_ULPS, "Embree's ISA-specific rounding of t");
    assert!((hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6, "u={} v={}", hit.u, hit.v);
    // The direction is the point: (p1 − p0) × (p2 − p0) is +z, not −z.
    assert_vec_ulps(hit.ng, Vec3::Z, 1, "rounding of Embree's Ng and its normalization");
    assert_eq!((hit.geom_id, hit.prim_id), (0, 0));
    // From behind: no culling.
    let back = accel.intersect(&Ray::new(Vec3::new(0.25, 0.25, -2.0), Vec3::Z)).unwrap();
    assert_ulps(back.t, 2.0, T_ULPS, "Embree's ISA-specific rounding of t");
    assert_vec_ulps(back.ng, Vec3::Z, 1, "rounding of Embree's Ng and its normalization");
}

#[test]
fn sphere_from_inside_hits_far_side() {
    let spheres = vec![Shape::Spheres(Arc::new(vec![Sphere { center: Vec3::ZERO, radius: 2.0 }]))];
    let accel = EmbreeAccel::build(&spheres, &AccelOptions::default()).unwrap();
    let hit = accel.intersect(&Ray::new(Vec3::ZERO, Vec3::X)).unwrap();
    assert!((hit.t - 2.0).abs() < 1e-5, "t = {}", hit.t);
    assert!((hit.ng - Vec3::X).length() < 1e-5);
    let outside = accel.intersect(&Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X)).unwrap();
    assert!((outside.t - 3.0).abs() < 1e-5, "t = {}", outside.t);
}

#[test]
fn invalid_rays_miss_without_reaching_embree() {
    let accel = EmbreeAccel::build(&one_triangle(), &AccelOptions::default()).unwrap();
    for ray in [
        Ray::new(Vec3::new(f32::NAN, 0.0, 1.0), -Vec3::Z),
        Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::new(0.0, f32::INFINITY, -1.0)),
        Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::ZERO),
        Ray::with_range(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, 2.0, 1.0),
    ] {
        assert_eq!(accel.intersect(&ray), None);
        assert!(!accel.occluded(&ray));
    }
}

#[test]
fn occlusion_respects_range() {
    let accel = EmbreeAccel::build(&one_triangle(), &AccelOptions::default()).unwrap();
    let o = Vec3::new(0.25, 0.25, 1.0);
    assert!(accel.occluded(&Ray::with_range(o, -Vec3::Z, 0.0, 2.0)));
    assert!(!accel.occluded(&Ray::with_range(o, -Vec3::Z, 0.0, 0.5)));
    assert!(!accel.occluded(&Ray::with_range(o, -Vec3::Z, 1.5, 3.0)));
    // A surface exactly at the end of a shadow ray does not occlude it.
    assert!(!accel.occluded(&Ray::with_range(o, -Vec3::Z, 0.0, 1.0)));
}

#[test]
fn degenerate_triangles_are_never_hit() {
    let mesh = TriangleMesh::new(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(f32::NAN, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
        ],
        // NaN vertex, out-of-range index, zero area (collinear), then a good one.
        vec![[3, 1, 2], [0, 1, 99], [0, 1, 4], [0, 1, 2]],
    );
    let accel = EmbreeAccel::build(&[Shape::Triangles(Arc::new(mesh))], &AccelOptions::default()).unwrap();
    assert_eq!(accel.info().primitives, 1);
    let hit = accel.intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z)).unwrap();
    assert_eq!(hit.prim_id, 3);
    assert_eq!(accel.intersect(&Ray::new(Vec3::new(1.5, 0.0, 1.0), -Vec3::Z)), None);
}

#[test]
fn packets_agree_with_single_rays() {
    let accel = EmbreeAccel::build(&one_triangle(), &AccelOptions::default()).unwrap();
    let rays: Vec<Ray> = (0..37)
        .map(|i| {
            let x = (i % 7) as f32 / 6.0;
            let y = (i / 7) as f32 / 5.0;
            if i == 5 { Ray::new(Vec3::NAN, Vec3::Z) } else { Ray::new(Vec3::new(x, y, 1.0), -Vec3::Z) }
        })
        .collect();
    let single: Vec<_> = rays.iter().map(|r| accel.intersect(r)).collect();
    for w in [4, 8, 16] {
        let mut hits = vec![None; rays.len()];
        match w {
            4 => rays.chunks(4).zip(hits.chunks_mut(4)).for_each(|(r, h)| accel.intersect4(r, h)),
            8 => rays.chunks(8).zip(hits.chunks_mut(8)).for_each(|(r, h)| accel.intersect8(r, h)),
            _ => rays.chunks(16).zip(hits.chunks_mut(16)).for_each(|(r, h)| accel.intersect16(r, h)),
        }
        for (k, (p, s)) in hits.iter().zip(&single).enumerate() {
            assert_same_hit(p, s, &format!("packet width {w}, ray {k}"));
        }
    }
}

#[test]
fn single_rays_in_a_batch_give_the_bits_of_intersect() {
    // `intersect_each` answers each ray with rtcIntersect1, whatever the packet width:
    // the hits of `intersect` to the bit, on triangles (where packets round otherwise)
    // and spheres, with invalid rays among them.
    let (mut shapes, mut rays) = sphere_field();
    shapes.push(Shape::Triangles(Arc::new(crate::geom::shape::generate::icosphere(Vec3::splat(5.0), 3.0, 5))));
    for k in (0..rays.len()).step_by(41) {
        rays[k].d = [Vec3::new(0.0, f32::NAN, 1.0), Vec3::ZERO][k % 2];
    }
    let bits =
        |h: &Option<Hit>| h.map(|h| ([h.t, h.u, h.v, h.ng.x, h.ng.y, h.ng.z].map(f32::to_bits), h.geom_id, h.prim_id));
    for width in [1, 4, 8, 16] {
        let options = AccelOptions { packet_width: Some(width), ..AccelOptions::default() };
        let Ok(embree) = EmbreeAccel::build(&shapes, &options) else { continue };
        let mut each = vec![None; rays.len()];
        embree.intersect_each(&rays, &mut each);
        let mut triangles = 0;
        for (i, ray) in rays.iter().enumerate() {
            let want = embree.intersect(ray);
            assert_eq!(bits(&each[i]), bits(&want), "width {width}, ray {i}: {ray:?}");
            triangles += usize::from(want.is_some_and(|h| h.geom_id == 1));
        }
        assert!(triangles > 1000, "width {width}: {triangles} triangle hits");
    }
}

/// The same hit or miss on the same primitive, bit for bit, and t, u, v and the
/// normal within [`T_ULPS`]: Embree's packet kernels and its single-ray kernel are
/// different code, free to round differently.
#[track_caller]
fn assert_same_hit(a: &Option<Hit>, b: &Option<Hit>, what: &str) {
    match (a, b) {
        (None, None) => {}
        (Some(a), Some(b)) => {
            assert_eq!((a.geom_id, a.prim_id), (b.geom_id, b.prim_id), "{what}");
            let why = format!("{what}: Embree's packet and single-ray kernels round apart");
            assert_ulps(a.t, b.t, T_ULPS, &why);
            // Absolute for the barycentrics, which may be 0 (ulps of 0 are no measure).
            assert!((a.u - b.u).abs() <= 1e-6 && (a.v - b.v).abs() <= 1e-6, "{what}: {a:?} vs {b:?}");
            assert_vec_ulps(a.ng, b.ng, T_ULPS, &why);
        }
        _ => panic!("{what}: {a:?} vs {b:?}"),
    }
}

#[test]
fn a_forced_isa_sets_the_native_packet_widths() {
    // Embree sets RTC_DEVICE_PROPERTY_NATIVE_RAY{4,8,16}_SUPPORTED from the ISA the
    // device enabled, so forcing one shows there; and `Config::isa` predicts it.
    for isa in Isa::on_this_cpu() {
        let config = Config::parse(&format!("isa={}", isa.config_name())).unwrap();
        let info = Device::new(&config.device_string()).unwrap().info();
        assert_eq!(info.native_width(), isa.native_width(), "{isa:?}: {info:?}");
        assert_eq!(config.isa().map(|(i, _)| i), Some(isa));
    }
    if Isa::Avx.on_cpu() {
        let default = Device::new("verbose=0").unwrap().info();
        let sse42 = Device::new("verbose=0,isa=sse4.2").unwrap().info();
        assert!(default.native_ray8 && !sse42.native_ray8, "isa=sse4.2 turns 8-wide packets off");
        assert_eq!(sse42.packet_isa(), "SSE2 or SSE4.2");
    }
}

#[test]
fn an_isa_the_cpu_lacks_is_an_error() {
    for isa in Isa::ALL.into_iter().filter(|i| !i.on_cpu()) {
        match Device::new(&format!("verbose=0,isa={}", isa.config_name())) {
            Err(Error::Embree { code, message }) => {
                assert_eq!(code, sys::RTC_ERROR_UNSUPPORTED_CPU, "{message}");
                assert!(message.contains("lacks the ISA"), "{message}");
            }
            other => panic!("{isa:?} on a CPU without it: {:?}", other.map(|d| d.info())),
        }
    }
}

#[test]
fn errors_become_rust_errors() {
    let device = Device::new("verbose=0").unwrap();
    assert!(device.check("fresh device").is_ok());
    // SAFETY: an unknown geometry type is an invalid argument; Embree reports it
    // through the device's callback and returns null.
    let geom = unsafe { sys::rtcNewGeometry(device.raw, 9999) };
    assert!(geom.is_null());
    match device.check("probe") {
        Err(Error::Embree { code, message }) => {
            assert_ne!(code, sys::RTC_ERROR_NONE);
            assert!(message.starts_with("probe: ") && message.len() > "probe: ".len(), "{message}");
            eprintln!("recorded: {message}");
        }
        other => panic!("expected an Embree error, got {other:?}"),
    }
    assert!(device.check("after").is_ok(), "an error is reported once");
}

/// Spheres (some invalid) among which random rays start outside, inside and on them.
fn sphere_field() -> (Vec<Shape>, Vec<Ray>) {
    let mut rng = crate::geom::SplitMix64(5);
    let mut spheres: Vec<Sphere> = (0..300)
        .map(|_| Sphere {
            center: Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 8.0,
            radius: 0.05 + 0.5 * rng.next_f32(),
        })
        .collect();
    // Invalid ones keep their places (and the valid ones their ids).
    spheres[3].center.x = f32::NAN;
    spheres[10].radius = 0.0;
    spheres[11].radius = -1.0;
    spheres[12].radius = f32::INFINITY;
    let rays = (0..20_000)
        .map(|k| {
            let d = rng.unit_vector();
            let o = match k % 3 {
                // Inside or on a sphere: refracted and exiting rays.
                0 => {
                    let s = spheres[(k / 3) % spheres.len()];
                    s.center + d * (s.radius * rng.next_f32())
                }
                _ => Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 12.0 - 2.0,
            };
            let t_max = if k % 5 == 0 { 3.0 * rng.next_f32() } else { f32::INFINITY };
            Ray::with_range(o, d * (0.5 + rng.next_f32()), 0.0, t_max)
        })
        .collect();
    (vec![Shape::Spheres(Arc::new(spheres))], rays)
}

#[test]
fn user_geometry_spheres_hit_as_our_bvh_does_bit_for_bit() {
    // Embree's spheres run our BVH's sphere test in its callbacks, so both backends
    // give the same t, normal and ids, to the bit, through single rays, every packet
    // width and occlusion.
    let (shapes, rays) = sphere_field();
    let bvh = crate::accel::bvh::Bvh::build(&shapes, &Default::default());
    let bits = |h: &Option<Hit>| h.map(|h| (h.t.to_bits(), h.ng.to_array().map(f32::to_bits), h.geom_id, h.prim_id));
    let mut hits = 0;
    for width in [1, 4, 8, 16] {
        let options = AccelOptions { packet_width: Some(width), ..AccelOptions::default() };
        let Ok(embree) = EmbreeAccel::build(&shapes, &options) else { continue };
        assert_eq!(embree.info().primitives, 296, "the four invalid spheres are left out");
        let mut batch = vec![None; rays.len()];
        embree.intersect_batch(&rays, &mut batch);
        let mut occluded = vec![false; rays.len()];
        embree.occluded_batch(&rays, &mut occluded);
        for (i, ray) in rays.iter().enumerate() {
            let want = bvh.intersect(ray);
            assert_eq!(bits(&embree.intersect(ray)), bits(&want), "width {width}, ray {i}: {ray:?}");
            assert_eq!(bits(&batch[i]), bits(&want), "batch of width {width}, ray {i}: {ray:?}");
            assert_eq!(embree.occluded(ray), bvh.occluded(ray), "width {width}, ray {i}: {ray:?}");
            assert_eq!(occluded[i], bvh.occluded(ray), "batch of width {width}, ray {i}: {ray:?}");
            if let Some(h) = want {
                hits += 1;
                assert!(![3, 10, 11, 12].contains(&h.prim_id), "an invalid sphere hit: {h:?}");
            }
        }
    }
    assert!(hits > 4 * 8000, "{hits} hits over the four widths");
}
