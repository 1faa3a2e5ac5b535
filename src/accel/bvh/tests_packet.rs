//! The packet closest hit (`packet.rs`) against the single-ray one, ray by ray: on
//! meshes and spheres, with both kernels, camera rays and incoherent ones (packets of
//! mixed direction signs), in batches of every length, with invalid rays and ranges cut
//! short among them, on an empty tree and on a tree deep enough to overflow the short
//! stack.

use std::sync::Arc;

use glam::Vec3;

use super::tests::{mesh, spheres};
use super::tests_batch::mixed_scene;
use super::tests_random::{rays_along_stack, triangle_stack};
use super::{Bvh, BvhOptions, Kernel, PACKET};
use crate::accel::{Accel, workload};
use crate::geom::shape::generate;
use crate::geom::{Aabb, Hit, Ray, Shape};

/// A hit's bits: t, u, v, the normal and the ids.
fn bits(h: &Option<Hit>) -> Option<([u32; 6], u32, u32)> {
    h.map(|h| {
        let f = [h.t, h.u, h.v, h.ng.x, h.ng.y, h.ng.z].map(f32::to_bits);
        (f, h.geom_id, h.prim_id)
    })
}

/// Camera rays of a 48×48 camera, incoherent rays from what they hit, those that hit
/// again with `t_max` at, just before and just after their hit and at half of it, and
/// invalid rays here and there.
fn rays(bvh: &Bvh, bounds: &Aabb) -> Vec<Ray> {
    let camera = workload::primary_rays(bounds, 48, 48);
    let points = workload::surface_points(bvh, &camera);
    let mut rays = camera.clone();
    for ray in workload::incoherent_rays(&points, 3) {
        rays.push(ray);
        if let Some(hit) = bvh.intersect(&ray) {
            let cut = [hit.t, hit.t * (1.0 - 1e-3), hit.t * (1.0 + 1e-3), 0.5 * hit.t];
            rays.extend(cut.map(|t_max| Ray { t_max, ..ray }));
        }
    }
    rays.extend(camera.iter().step_by(3).map(|r| Ray { t_max: bvh.intersect(r).map_or(1.0, |h| 0.5 * h.t), ..*r }));
    for k in (0..rays.len()).step_by(37) {
        rays[k].d = [Vec3::new(0.0, f32::NAN, 1.0), Vec3::new(0.0, f32::INFINITY, 1.0), Vec3::ZERO][k % 3];
    }
    rays
}

/// The single-ray hit of `ray` on a tree of the one primitive `(geom_id, prim_id)` of
/// `shapes`, its ids restored.
fn alone(shapes: &[Shape], ray: &Ray, geom_id: u32, prim_id: u32) -> Option<Hit> {
    let one = match &shapes[geom_id as usize] {
        Shape::Triangles(m) => {
            let p = m.triangle(prim_id as usize).expect("a valid triangle");
            mesh(p.to_vec(), vec![[0, 1, 2]])
        }
        Shape::Spheres(s) => spheres(&[(s[prim_id as usize].center, s[prim_id as usize].radius)]),
    };
    let hit = Bvh::build(&[one], &BvhOptions::default()).intersect(ray)?;
    Some(Hit { geom_id, prim_id, ..hit })
}

/// Batches of lengths 1, 2, …, 40, 1, 2, … through `intersect_batch` give
/// `intersect`'s hits, bit for bit; where the ids differ, the packet's primitive is
/// hit at exactly the same t (a tie). Returns (hits, ties).
fn assert_batches_agree(bvh: &Bvh, shapes: &[Shape], rays: &[Ray], what: &str) -> (usize, usize) {
    assert!(bvh.packets(), "{what}: the batches would be single rays");
    let single: Vec<Option<Hit>> = rays.iter().map(|r| bvh.intersect(r)).collect();
    let mut out = vec![None; rays.len()];
    let mut start = 0;
    for len in (1..=40).cycle() {
        let end = (start + len).min(rays.len());
        out[start..end].fill(Some(Hit { t: -1.0, u: 0.0, v: 0.0, ng: Vec3::X, geom_id: 9, prim_id: 9 }));
        bvh.intersect_batch(&rays[start..end], &mut out[start..end]);
        start = end;
        if start == rays.len() {
            break;
        }
    }
    let mut ties = 0;
    for (k, (got, want)) in out.iter().zip(&single).enumerate() {
        if bits(got) == bits(want) {
            continue;
        }
        let (Some(g), Some(w)) = (got, want) else {
            panic!("{what}: ray {k} {:?}: packet {got:?}, single {want:?}", rays[k])
        };
        assert_eq!(g.t.to_bits(), w.t.to_bits(), "{what}: ray {k} {:?}: packet {g:?}, single {w:?}", rays[k]);
        let other = alone(shapes, &rays[k], g.geom_id, g.prim_id);
        assert_eq!(bits(&other), bits(got), "{what}: ray {k} {:?}: packet {g:?}, single {w:?}", rays[k]);
        ties += 1;
    }
    (single.iter().flatten().count(), ties)
}

#[test]
fn packet_closest_hits_equal_single_rays() {
    let (shapes, bounds) = mixed_scene();
    for options in [BvhOptions::default(), BvhOptions { max_leaf_size: 2, ..BvhOptions::default() }] {
        let mut bvh = Bvh::build(&shapes, &options);
        assert!(!bvh.packets(), "single rays are the default");
        bvh.set_packets(true);
        let rays = rays(&bvh, &bounds);
        for kernel in [Kernel::Portable, Kernel::Avx2] {
            if !bvh.set_kernel(kernel) {
                eprintln!("NOTICE: no {kernel:?} on this CPU");
                continue;
            }
            let what = format!("{kernel:?}, leaves ≤ {}", options.max_leaf_size);
            let (hits, ties) = assert_batches_agree(&bvh, &shapes, &rays, &what);
            eprintln!("{what}: {hits} hits of {} rays, {ties} ties", rays.len());
            assert!(hits > rays.len() / 5 && hits < rays.len() - rays.len() / 10, "{hits} of {}", rays.len());
            assert!(ties * 1000 <= hits, "{what}: {ties} ties in {hits} hits");
        }
    }
}

#[test]
fn batches_without_packets_are_single_rays() {
    let shapes = vec![Shape::Triangles(Arc::new(generate::icosphere(Vec3::splat(0.5), 0.4, 4)))];
    let bvh = Bvh::build(&shapes, &BvhOptions::default());
    assert!(!bvh.packets());
    let rays = workload::primary_rays(&Aabb { min: Vec3::splat(0.1), max: Vec3::splat(0.9) }, 24, 24);
    let mut out = vec![None; rays.len()];
    bvh.intersect_batch(&rays, &mut out);
    let single: Vec<Option<Hit>> = rays.iter().map(|r| bvh.intersect(r)).collect();
    assert_eq!(out.iter().map(bits).collect::<Vec<_>>(), single.iter().map(bits).collect::<Vec<_>>());
    assert!(single.iter().flatten().count() > 100);
}

#[test]
fn packets_on_an_empty_tree_and_of_invalid_rays_miss() {
    let fill = Some(Hit { t: 1.0, u: 0.0, v: 0.0, ng: Vec3::X, geom_id: 0, prim_id: 0 });
    let ray = Ray::new(Vec3::ZERO, Vec3::X);
    let mut empty = Bvh::build(&[], &BvhOptions::default());
    empty.set_packets(true);
    let mut out = [fill; 3];
    empty.intersect_batch(&[ray; 3], &mut out);
    assert_eq!(out, [None; 3]);
    let mut one = Bvh::build(&[spheres(&[(Vec3::new(2.0, 0.0, 0.0), 0.5)])], &BvhOptions::default());
    one.set_packets(true);
    let nan = Ray::new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0));
    let rays = [ray, nan, Ray::with_range(Vec3::ZERO, Vec3::X, 0.0, 1.0), Ray { t_max: f32::INFINITY, ..ray }];
    let mut out = [fill; 4];
    one.intersect_batch(&rays, &mut out);
    assert_eq!(out.map(|h| h.map(|h| h.t)), [Some(1.5), None, None, Some(1.5)]);
    let mut out = [fill; 2];
    one.intersect_batch(&[nan, nan], &mut out);
    assert_eq!(out, [None; 2]);
}

/// Packets of rays along a stack of triangles that all cross the z axis hit every box
/// of the tree: they overflow the short stack, start over and agree.
#[test]
fn packets_that_overflow_the_short_stack_start_over_and_agree() {
    let shapes = vec![triangle_stack(20_000)];
    let mut bvh = Bvh::build(&shapes, &BvhOptions { max_leaf_size: 1, ..BvhOptions::default() });
    bvh.set_packets(true);
    let mut rng = crate::geom::SplitMix64(11);
    let rays = rays_along_stack((0..100).map(|_| (0.6 * rng.next_f32() - 0.3, 0.6 * rng.next_f32() - 0.3)));
    for kernel in [Kernel::Portable, Kernel::Avx2] {
        if !bvh.set_kernel(kernel) {
            continue;
        }
        let before = super::packet::PACKET_RESTARTS.with(std::cell::Cell::get);
        let (hits, ties) = assert_batches_agree(&bvh, &shapes, &rays, &format!("{kernel:?}, deep"));
        assert_eq!((hits, ties), (rays.len(), 0));
        let restarts = super::packet::PACKET_RESTARTS.with(std::cell::Cell::get) - before;
        assert!(restarts >= rays.len() / (2 * PACKET), "only {restarts} restarts: the test would prove little");
    }
}
