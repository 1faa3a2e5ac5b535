//! Occlusion packets (`rtcOccluded4/8/16`) against `rtcOccluded1`, ray by ray: on the
//! dragon (when `SNELL_ASSETS` has it) or generated meshes, at the edges of the range,
//! with invalid lanes masked off, in partial packets of every size, with instances;
//! and against our BVH.

use std::path::Path;
use std::sync::Arc;

use super::*;
use crate::accel::bvh::{Bvh, TwoLevel};
use crate::accel::workload;
use crate::geom::shape::generate;
use crate::geom::{Aabb, TriangleMesh};

const WIDTHS: [usize; 3] = [4, 8, 16];

/// The Stanford dragon from `SNELL_ASSETS` (every primitive, node transforms ignored).
fn dragon() -> Option<TriangleMesh> {
    let dir = std::env::var_os("SNELL_ASSETS").filter(|d| !d.is_empty());
    let Some(path) = dir.map(|d| Path::new(&d).join("meshes/stanford_dragon_vrip.glb")).filter(|p| p.exists()) else {
        eprintln!(
            "NOTICE: no SNELL_ASSETS/meshes/stanford_dragon_vrip.glb: occlusion packets on generated meshes only"
        );
        return None;
    };
    let (document, buffers, _) = gltf::import(&path).expect("the dragon loads");
    let (mut positions, mut indices) = (Vec::new(), Vec::new());
    for primitive in document.meshes().flat_map(|m| m.primitives().collect::<Vec<_>>()) {
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        let base = positions.len() as u32;
        positions.extend(reader.read_positions().expect("positions").map(Vec3::from));
        let flat: Vec<u32> = reader.read_indices().expect("indices").into_u32().collect();
        indices.extend(flat.chunks_exact(3).map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }
    Some(TriangleMesh::new(positions, indices))
}

fn bounds_of(shapes: &[Shape]) -> Aabb {
    shapes.iter().fold(Aabb::EMPTY, |b, s| match s {
        Shape::Triangles(m) => b.union(m.bounds()),
        Shape::Spheres(s) => s.iter().fold(b, |b, s| b.union(s.bounds())),
    })
}

/// `rtcOccluded<width>` over up to `width` rays.
fn packet(accel: &EmbreeAccel, width: usize, rays: &[Ray], out: &mut [bool]) {
    match width {
        4 => accel.occluded4(rays, out),
        8 => accel.occluded8(rays, out),
        _ => accel.occluded16(rays, out),
    }
}

/// Every width's packets, filled with 1..=width rays each, give `occluded`'s answers
/// (`rtcOccluded1` behind the validity check) ray by ray; so does `occluded_batch` at
/// every packet width. Returns how many rays are occluded.
fn assert_packets_agree(accel: &EmbreeAccel, rays: &[Ray], what: &str) -> usize {
    let single: Vec<bool> = rays.iter().map(|r| accel.occluded(r)).collect();
    let mut out = vec![false; rays.len()];
    for width in WIDTHS {
        for size in 1..=width {
            out.fill(!single[0]);
            for (r, o) in rays.chunks(size).zip(out.chunks_mut(size)) {
                packet(accel, width, r, o);
            }
            if let Some(k) = (0..rays.len()).find(|&k| out[k] != single[k]) {
                panic!("{what}: rtcOccluded{width} in packets of {size}, ray {k} {:?}: {}", rays[k], out[k]);
            }
        }
    }
    single.iter().filter(|&&o| o).count()
}

/// Shadow rays toward the quad light from the surface seen by a 64×64 camera, and
/// segments along random rays from that surface ending a little before and a little
/// beyond what they hit; then the same segments ending exactly at it (from `.1` on:
/// a hit at the end of the range is not promised either way, so the backends may
/// differ there).
fn test_rays(accel: &dyn Accel, bounds: &Aabb) -> (Vec<Ray>, usize) {
    let camera = workload::primary_rays(bounds, 64, 64);
    let points = workload::surface_points(accel, &camera);
    let mut rays = workload::area_shadow_rays(bounds, &points, 16, 3).rays;
    let mut ties = Vec::new();
    for ray in workload::incoherent_rays(&points, 5) {
        if let Some(hit) = accel.intersect(&ray) {
            rays.extend([hit.t * (1.0 - 1e-3), hit.t * (1.0 + 1e-3)].map(|t_max| Ray { t_max, ..ray }));
            ties.push(Ray { t_max: hit.t, ..ray });
        }
    }
    let untied = rays.len();
    rays.extend(ties);
    (rays, untied)
}

#[test]
fn occlusion_packets_agree_with_single_rays_on_a_mesh() {
    let shapes = match dragon() {
        Some(mesh) => vec![Shape::Triangles(Arc::new(mesh))],
        None => vec![
            Shape::Triangles(Arc::new(generate::icosphere(Vec3::splat(0.5), 0.4, 6))),
            Shape::Triangles(Arc::new(generate::triangle_soup(20_000, 0.02, 9))),
        ],
    };
    let embree = EmbreeAccel::build(&shapes, &AccelOptions::default()).unwrap();
    let (rays, untied) = test_rays(&embree, &bounds_of(&shapes));
    let occluded = assert_packets_agree(&embree, &rays, "mesh");
    assert!(occluded > rays.len() / 20 && occluded < rays.len() - rays.len() / 20, "{occluded} of {}", rays.len());
    // Our BVH: the same answers, but for the rare edge tie the agreement tests allow.
    let bvh = Bvh::build(&shapes, &Default::default());
    let differ = rays[..untied].iter().filter(|r| bvh.occluded(r) != embree.occluded(r)).count();
    eprintln!("occlusion on the mesh: {occluded} of {} rays occluded, BVH differs on {differ} of {untied}", rays.len());
    assert!(differ <= untied / 20_000, "{differ} of {untied} rays");
}

#[test]
fn occlusion_batches_take_each_packet_width() {
    let shapes = vec![Shape::Triangles(Arc::new(generate::icosphere(Vec3::splat(0.5), 0.4, 4)))];
    let bounds = bounds_of(&shapes);
    let reference = EmbreeAccel::build(&shapes, &AccelOptions { packet_width: Some(1), ..Default::default() }).unwrap();
    let rays = test_rays(&reference, &bounds).0;
    let single: Vec<bool> = rays.iter().map(|r| reference.occluded(r)).collect();
    for width in [None, Some(1), Some(4), Some(8), Some(16)] {
        let accel = EmbreeAccel::build(&shapes, &AccelOptions { packet_width: width, ..Default::default() }).unwrap();
        // Batches of every length from 1 to 37, as shading points make them.
        let mut out = vec![false; rays.len()];
        let mut start = 0;
        for len in (1..=37).cycle() {
            let end = (start + len).min(rays.len());
            accel.occluded_batch(&rays[start..end], &mut out[start..end]);
            start = end;
            if start == rays.len() {
                break;
            }
        }
        assert_eq!(out, single, "packet width {width:?}");
    }
}

/// Rays from z = 1 straight down at a triangle in z = 0 (corners (0, 0), (2, 0), (0, 2)),
/// and whether they are occluded.
fn edge_cases() -> Vec<(Ray, bool)> {
    let o = Vec3::new(0.25, 0.25, 1.0);
    vec![
        (Ray::with_range(o, -Vec3::Z, 0.0, 2.0), true),
        // A surface exactly at the end of the range does not occlude (shadow_t_max).
        (Ray::with_range(o, -Vec3::Z, 0.0, 1.0), false),
        (Ray::with_range(o, -2.0 * Vec3::Z, 0.0, 0.5), false),
        (Ray::with_range(o, -Vec3::Z, 0.0, 1.001), true),
        (Ray::with_range(o, -Vec3::Z, 0.0, 0.5), false),
        (Ray::with_range(o, -Vec3::Z, 1.5, 3.0), false),
        (Ray::with_range(o, -Vec3::Z, 0.0, f32::INFINITY), true),
        // Invalid rays: masked off, not occluded, whatever they would hit.
        (Ray::new(Vec3::new(f32::NAN, 0.25, 1.0), -Vec3::Z), false),
        (Ray::new(o, Vec3::new(0.0, f32::INFINITY, -1.0)), false),
        (Ray::new(o, Vec3::new(0.0, 0.0, f32::NAN)), false),
        (Ray::new(o, Vec3::ZERO), false),
        (Ray::with_range(o, -Vec3::Z, 2.0, 1.0), false),
        (Ray::with_range(o, -Vec3::Z, f32::NAN, 2.0), false),
        (Ray::new(Vec3::new(0.25, 0.25, 1e30), -Vec3::Z), false),
        (Ray::new(Vec3::new(2.0, 2.0, 1.0), -Vec3::Z), false),
    ]
}

#[test]
fn occlusion_packets_answer_the_edge_cases_and_mask_invalid_rays() {
    let mesh = TriangleMesh::new(vec![Vec3::ZERO, 2.0 * Vec3::X, 2.0 * Vec3::Y], vec![[0, 1, 2]]);
    let shapes = vec![Shape::Triangles(Arc::new(mesh))];
    let embree = EmbreeAccel::build(&shapes, &AccelOptions::default()).unwrap();
    let bvh = Bvh::build(&shapes, &Default::default());
    let cases = edge_cases();
    for (k, (ray, expected)) in cases.iter().enumerate() {
        assert_eq!(embree.occluded(ray), *expected, "occluded1, case {k} {ray:?}");
        // A surface exactly at the end of the range: not promised either way.
        if ray.t_max * ray.d.length() != 1.0 {
            assert_eq!(bvh.occluded(ray), *expected, "BVH, case {k} {ray:?}");
        }
    }
    // Every rotation of the cases, so that each sits in every lane beside the others.
    let rays: Vec<Ray> =
        (0..cases.len()).flat_map(|s| cases.iter().cycle().skip(s).take(cases.len())).map(|c| c.0).collect();
    assert_packets_agree(&embree, &rays, "edge cases");
}

#[test]
fn occlusion_packets_agree_with_single_rays_through_instances() {
    let prototype = generate::icosphere(Vec3::ZERO, 0.2, 4);
    let soup = generate::triangle_soup(5_000, 0.03, 4);
    let shapes = vec![Shape::Triangles(Arc::new(prototype)), Shape::Triangles(Arc::new(soup))];
    let instances: Vec<Instance> = (0..4)
        .map(|i| {
            let at = Vec3::new(0.25 + 0.5 * (i % 2) as f32, 0.3, 0.25 + 0.5 * (i / 2) as f32);
            let m = glam::Affine3A::from_scale_rotation_translation(
                Vec3::new(1.0, 0.5 + 0.25 * i as f32, 1.0),
                glam::Quat::from_rotation_y(0.3 * i as f32),
                at,
            );
            Instance::new(0, m).unwrap()
        })
        .collect();
    let embree = EmbreeAccel::build_instanced(&shapes, &instances, &AccelOptions::default()).unwrap();
    let bvh = TwoLevel::build(&shapes, &instances, &Default::default());
    let bounds = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
    let (rays, untied) = test_rays(&embree, &bounds);
    let occluded = assert_packets_agree(&embree, &rays, "instances");
    assert!(occluded > rays.len() / 20, "{occluded} of {}", rays.len());
    let differ = rays[..untied].iter().filter(|r| bvh.occluded(r) != embree.occluded(r)).count();
    assert!(differ <= untied / 20_000, "BVH differs on {differ} of {untied} rays");
}
