//! Embree's validity range, measured on the linked build in child processes (a ray
//! it asserts on aborts the whole process), and the backends' answers at its edge.
//!
//! `probe_child` is run by `validity_range_is_flt_large` as a child process of this
//! test binary (ignored when run directly): it traces one ray straight into Embree,
//! past [`Ray::is_valid`], and reports hit or miss, or dies with SIGABRT.

use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};
use std::sync::Arc;

use super::*;
use crate::accel::bvh::Bvh;
use crate::geom::float::{assert_ulps, next_float_up};
use crate::geom::{MAX_COORDINATE, TriangleMesh};

/// The variable that tells `probe_child` what to trace.
const PROBE_VAR: &str = "SNELL_EMBREE_PROBE";

/// Ways a ray reaches Embree.
const MODES: [&str; 8] =
    ["single", "occluded", "packet4", "packet8", "packet16", "occluded4", "occluded8", "occluded16"];

/// A triangle in the plane x = 0, facing +x, and one in z = 0, facing +z.
fn targets() -> Vec<Shape> {
    let mesh = TriangleMesh::new(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2], [3, 4, 5]],
    );
    vec![Shape::Triangles(Arc::new(mesh))]
}

/// A triangle in x = 0 made `s` times too large, and an instance scaling it by 1/`s`
/// back to the unit triangle (0, 0, 0), (0, 1, 0), (0, 0, 1).
fn scaled_instance(s: f32) -> (Vec<Shape>, Vec<Instance>) {
    let mesh = TriangleMesh::new(vec![Vec3::ZERO, Vec3::new(0.0, s, 0.0), Vec3::new(0.0, 0.0, s)], vec![[0, 1, 2]]);
    let instance = Instance::new(0, glam::Affine3A::from_scale(Vec3::splat(1.0 / s))).unwrap();
    (vec![Shape::Triangles(Arc::new(mesh))], vec![instance])
}

/// Traces `ray` by `mode`, unchecked, as `probe_child` does; `Some(hit)` or `None`.
fn trace_unchecked(accel: &EmbreeAccel, mode: &str, ray: &Ray) -> Option<bool> {
    let mut hits = [None; 16];
    let mut occluded = [false; 16];
    let rays = [*ray; 16];
    match mode {
        "single" => return Some(accel.intersect1(ray).is_some()),
        "occluded" => return Some(accel.occluded1(ray)),
        "occluded4" => accel.occluded4_lanes(&rays[..4], &mut occluded[..4], |_| true),
        "occluded8" => accel.occluded8_lanes(&rays[..8], &mut occluded[..8], |_| true),
        "occluded16" => accel.occluded16_lanes(&rays, &mut occluded, |_| true),
        "packet4" => accel.intersect4_lanes(&rays[..4], &mut hits[..4], |_| true),
        "packet8" => accel.intersect8_lanes(&rays[..8], &mut hits[..8], |_| true),
        "packet16" => accel.intersect16_lanes(&rays, &mut hits, |_| true),
        _ => return None,
    }
    Some(hits[0].is_some() || occluded[0])
}

#[test]
#[ignore = "a child process of validity_range_is_flt_large: it may abort"]
fn probe_child() {
    let spec = std::env::var(PROBE_VAR).expect("run by validity_range_is_flt_large, with SNELL_EMBREE_PROBE set");
    let words: Vec<&str> = spec.split_whitespace().collect();
    let v: Vec<f32> = words[1..].iter().map(|w| w.parse().expect("a float")).collect();
    let ray = Ray::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
    if words[0] == "instanced" {
        // Through the public paths: rays some instance carries beyond the range miss.
        let (shapes, instances) = scaled_instance(v[6]);
        let embree = EmbreeAccel::build_instanced(&shapes, &instances, &AccelOptions::default()).unwrap();
        let bvh = crate::accel::bvh::TwoLevel::build(&shapes, &instances, &Default::default());
        let (e, b) = (embree.intersect(&ray), bvh.intersect(&ray));
        assert_eq!(e.is_some(), b.is_some(), "{e:?} vs {b:?}");
        assert_eq!(embree.occluded(&ray), bvh.occluded(&ray));
        let mut packet = [None; 8];
        embree.intersect8(&[ray; 8], &mut packet);
        assert!(packet.iter().all(|p| p.is_some() == e.is_some()));
        let mut occluded = [e.is_none(); 16];
        embree.occluded16(&[ray; 16], &mut occluded);
        assert!(occluded.iter().all(|&o| o == e.is_some()), "{occluded:?}");
        println!("probe: {}", if e.is_some() { "hit" } else { "miss" });
        return;
    }
    let accel = EmbreeAccel::build(&targets(), &AccelOptions::default()).unwrap();
    let hit = trace_unchecked(&accel, words[0], &ray).expect("a known mode");
    println!("probe: {}", if hit { "hit" } else { "miss" });
}

/// How a probe of `mode` with origin `o` and direction `d` ended: `Ok(hit)`, or
/// `Err(signal)`.
fn probe(mode: &str, o: Vec3, d: Vec3) -> std::result::Result<bool, i32> {
    probe_with(mode, o, d, 1.0)
}

/// [`probe`] with `s` for the `instanced` mode's [`scaled_instance`].
fn probe_with(mode: &str, o: Vec3, d: Vec3, s: f32) -> std::result::Result<bool, i32> {
    let exe = std::env::current_exe().unwrap();
    // No core file for the expected aborts.
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -c 0 && exec \"$0\" \"$@\"")
        .arg(exe)
        .args(["--exact", "accel::embree::tests_range::probe_child", "--ignored", "--nocapture"])
        .env(PROBE_VAR, format!("{mode} {} {} {} {} {} {} {s}", o.x, o.y, o.z, d.x, d.y, d.z))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    match out.status.signal() {
        Some(signal) => Err(signal),
        None if stdout.contains("probe: hit") => Ok(true),
        None if stdout.contains("probe: miss") => Ok(false),
        None => panic!("probe {mode} {o} {d}: {:?}\n{stdout}\n{}", out.status, String::from_utf8_lossy(&out.stderr)),
    }
}

/// Embree accepts every origin and direction component up to ±FLT_LARGE and, in this
/// build (Debian keeps its asserts), aborts one float beyond, on every path in.
#[test]
fn validity_range_is_flt_large() {
    let (inside, outside) = (MAX_COORDINATE, next_float_up(MAX_COORDINATE));
    // Aimed at the triangle in x = 0: from +x with the origin at the bound, and from
    // x = 1 with the direction's x at the bound.
    let cases = |x: f32| [(Vec3::new(x, 0.25, 0.25), -Vec3::X), (Vec3::new(1.0, 0.25, 0.25), Vec3::new(-x, 0.0, 0.0))];
    let mut report = Vec::new();
    let mut aborted = false;
    for mode in MODES {
        for (o, d) in cases(inside) {
            let r = probe(mode, o, d);
            assert_eq!(r, Ok(true), "{mode}: origin {o}, direction {d} is within Embree's range");
            report.push(format!("{mode} {o} {d}: {r:?}"));
        }
        for (o, d) in cases(outside) {
            let r = probe(mode, o, d);
            // SIGABRT from Embree's assert; a build without asserts would answer.
            assert!(matches!(r, Err(6) | Ok(_)), "{mode}: origin {o}, direction {d}: {r:?}");
            aborted |= r.is_err();
            report.push(format!("{mode} {o} {d}: {r:?}"));
        }
    }
    eprintln!("Embree's validity range:\n{}", report.join("\n"));
    if !aborted {
        eprintln!("NOTICE: this Embree build does not assert on invalid rays");
    }
}

/// A world ray from x = 10⁶ into an instance scaled by 2·10⁻¹³ reaches 5·10¹⁸ in its
/// space, where Embree asserts (`bvh_intersector1.cpp:59`, measured): both backends
/// answer it with a miss instead, and still hit from x = 1 (5·10¹² in its space).
#[test]
fn rays_an_instance_carries_beyond_the_range_miss_on_both_backends() {
    let (o_far, o_near, d) = (Vec3::new(1e6, 0.25, 0.25), Vec3::new(1.0, 0.25, 0.25), -Vec3::X);
    assert_eq!(probe_with("instanced", o_far, d, 5e12), Ok(false), "carried to 5e18: a miss, no abort");
    assert_eq!(probe_with("instanced", o_near, d, 5e12), Ok(true), "carried to 5e12: a hit");
    assert_eq!(probe_with("instanced", o_far, d, 1e10), Ok(true), "carried to 1e16: a hit");
}

/// Just inside the bound both backends trace the ray; just outside both answer a
/// miss without tracing, alone or in a packet beside valid rays.
#[test]
fn both_backends_agree_at_the_bound() {
    let shapes = targets();
    let embree = EmbreeAccel::build(&shapes, &AccelOptions::default()).unwrap();
    let bvh = Bvh::build(&shapes, &Default::default());
    let (inside, outside) = (MAX_COORDINATE, next_float_up(MAX_COORDINATE));
    let mut rays = Vec::new();
    for x in [inside, -inside, outside, -outside] {
        let hits = x.abs() == inside;
        // Origins far out on the x and z axes, aimed back at the triangles in x = 0
        // and z = 0 (no culling: from either side).
        rays.push((Ray::new(Vec3::new(x, 0.25, 0.25), Vec3::new(-x.signum(), 0.0, 0.0)), hits));
        rays.push((Ray::new(Vec3::new(0.25, 0.25, x), Vec3::new(0.0, 0.0, -x.signum())), hits));
        // A direction component at the bound, from x = ±1 (t = 1/|x|).
        rays.push((Ray::new(Vec3::new(x.signum(), 0.25, 0.25), Vec3::new(-x, 0.0, 0.0)), hits));
    }
    let batch: Vec<Ray> = rays.iter().map(|r| r.0).collect();
    let mut packets = vec![None; batch.len()];
    let mut occluded = vec![false; batch.len()];
    for width in [4, 8, 16] {
        for ((r, h), o) in batch.chunks(width).zip(packets.chunks_mut(width)).zip(occluded.chunks_mut(width)) {
            match width {
                4 => (embree.intersect4(r, h), embree.occluded4(r, o)),
                8 => (embree.intersect8(r, h), embree.occluded8(r, o)),
                _ => (embree.intersect16(r, h), embree.occluded16(r, o)),
            };
        }
        for (k, (((ray, hits), packet), occluded)) in rays.iter().zip(&packets).zip(&occluded).enumerate() {
            let (e, b) = (embree.intersect(ray), bvh.intersect(ray));
            assert_eq!(e.is_some(), *hits, "Embree, ray {k} {ray:?}");
            assert_eq!(b.is_some(), *hits, "BVH, ray {k} {ray:?}");
            assert_eq!(packet.is_some(), *hits, "Embree packet of {width}, ray {k} {ray:?}");
            assert_eq!(embree.occluded(ray), *hits, "Embree occlusion, ray {k}");
            assert_eq!(*occluded, *hits, "Embree occlusion packet of {width}, ray {k} {ray:?}");
            assert_eq!(bvh.occluded(ray), *hits, "BVH occlusion, ray {k}");
            if let (Some(e), Some(b), Some(p)) = (e, b, packet) {
                assert_eq!((e.geom_id, e.prim_id), (b.geom_id, b.prim_id), "ray {k}");
                assert_eq!((p.geom_id, p.prim_id), (b.geom_id, b.prim_id), "ray {k}");
                // t = 1.844e18 (or 1/1.844e18): both round the division of exact terms.
                assert_ulps(e.t, b.t, 4, "Embree's and the BVH's roundings of t = T/det");
                assert_ulps(p.t, e.t, 4, "Embree's packet and single-ray kernels round apart");
            }
        }
    }
}
