//! The batch any-hit (`batch.rs`) against the single-ray one, ray by ray: on meshes
//! and spheres, with both kernels, in batches of every length, with invalid rays
//! among valid ones, and on an empty tree.

use std::sync::Arc;

use glam::Vec3;

use super::tests::spheres;
use super::{Bvh, BvhOptions, Kernel};
use crate::accel::{Accel, workload};
use crate::geom::shape::generate;
use crate::geom::{Aabb, Ray, Shape};

/// Area-light shadow rays from the surface a 48×48 camera sees, segments of random
/// rays from it ending exactly at what they hit (and a little before and after), and
/// invalid rays here and there.
fn rays(bvh: &Bvh, bounds: &Aabb) -> Vec<Ray> {
    let camera = workload::primary_rays(bounds, 48, 48);
    let points = workload::surface_points(bvh, &camera);
    let mut rays = workload::area_shadow_rays(bounds, &points, 16, 1).rays;
    for ray in workload::incoherent_rays(&points, 2) {
        if let Some(hit) = bvh.intersect(&ray) {
            rays.extend([hit.t, hit.t * (1.0 - 1e-3), hit.t * (1.0 + 1e-3)].map(|t_max| Ray { t_max, ..ray }));
        }
    }
    for k in (0..rays.len()).step_by(37) {
        rays[k].d = [Vec3::new(0.0, f32::NAN, 1.0), Vec3::new(0.0, f32::INFINITY, 1.0), Vec3::ZERO][k % 3];
    }
    rays
}

/// Batches of lengths 1, 2, …, 40, 1, 2, … give `occluded`'s answers.
fn assert_batches_agree(bvh: &Bvh, rays: &[Ray], what: &str) -> usize {
    let single: Vec<bool> = rays.iter().map(|r| bvh.occluded(r)).collect();
    let mut out = vec![false; rays.len()];
    let mut start = 0;
    for len in (1..=40).cycle() {
        let end = (start + len).min(rays.len());
        out[start..end].fill(true);
        bvh.occluded_batch(&rays[start..end], &mut out[start..end]);
        start = end;
        if start == rays.len() {
            break;
        }
    }
    if let Some(k) = (0..rays.len()).find(|&k| out[k] != single[k]) {
        panic!("{what}: batch answers {} for ray {k} {:?}, single {}", out[k], rays[k], single[k]);
    }
    single.iter().filter(|&&o| o).count()
}

/// A sphere mesh, a soup of small triangles and three spheres in the unit box, and
/// that box: the scene of the batch and packet agreement tests.
pub(super) fn mixed_scene() -> (Vec<Shape>, Aabb) {
    let shapes = vec![
        Shape::Triangles(Arc::new(generate::icosphere(Vec3::new(0.3, 0.4, 0.5), 0.3, 5))),
        Shape::Triangles(Arc::new(generate::triangle_soup(30_000, 0.02, 3))),
        spheres(&[(Vec3::new(0.8, 0.5, 0.5), 0.15), (Vec3::new(0.5, 1.2, 0.7), 0.1), (Vec3::new(0.2, 0.9, 0.2), 0.05)]),
    ];
    (shapes, Aabb { min: Vec3::ZERO, max: Vec3::ONE })
}

#[test]
fn batch_any_hit_equals_single_rays() {
    let (shapes, bounds) = mixed_scene();
    for options in [BvhOptions::default(), BvhOptions { max_leaf_size: 2, ..BvhOptions::default() }] {
        let mut bvh = Bvh::build(&shapes, &options);
        let rays = rays(&bvh, &bounds);
        for kernel in [Kernel::Portable, Kernel::Avx2] {
            if !bvh.set_kernel(kernel) {
                eprintln!("NOTICE: no {kernel:?} on this CPU");
                continue;
            }
            let occluded =
                assert_batches_agree(&bvh, &rays, &format!("{kernel:?}, leaves ≤ {}", options.max_leaf_size));
            assert!(
                occluded > rays.len() / 10 && occluded < rays.len() - rays.len() / 10,
                "{occluded} of {}",
                rays.len()
            );
        }
    }
}

#[test]
fn batch_any_hit_on_an_empty_tree_and_invalid_rays() {
    let empty = Bvh::build(&[], &BvhOptions::default());
    let ray = Ray::new(Vec3::ZERO, Vec3::X);
    let mut out = [true; 3];
    empty.occluded_batch(&[ray; 3], &mut out);
    assert_eq!(out, [false; 3]);
    let one = Bvh::build(&[spheres(&[(Vec3::new(2.0, 0.0, 0.0), 0.5)])], &BvhOptions::default());
    let rays =
        [ray, Ray::new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0)), Ray::with_range(Vec3::ZERO, Vec3::X, 0.0, 1.0), ray];
    let mut out = [false; 4];
    one.occluded_batch(&rays, &mut out);
    assert_eq!(out, [true, false, false, true]);
}

/// Sixteen rays in random directions from one point inside a dense soup push many
/// entries per node: batches that overflow the short stack start over, and answer
/// as single rays do.
#[test]
fn incoherent_batches_that_overflow_the_short_stack_agree() {
    let shapes = vec![Shape::Triangles(Arc::new(generate::triangle_soup(100_000, 0.01, 8)))];
    let bvh = Bvh::build(&shapes, &BvhOptions { max_leaf_size: 1, ..BvhOptions::default() });
    let mut rng = crate::geom::SplitMix64(6);
    let mut rays = Vec::new();
    for _ in 0..300 {
        let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
        rays.extend((0..16).map(|_| Ray::with_range(o, rng.unit_vector(), 0.0, 0.05 + rng.next_f32())));
    }
    let single: Vec<bool> = rays.iter().map(|r| bvh.occluded(r)).collect();
    let mut out = vec![false; rays.len()];
    for (r, o) in rays.chunks(16).zip(out.chunks_mut(16)) {
        bvh.occluded_batch(r, o);
    }
    assert_eq!(out, single);
    let occluded = single.iter().filter(|&&o| o).count();
    assert!(occluded > rays.len() / 10 && occluded < rays.len() - rays.len() / 10, "{occluded} of {}", rays.len());
}

/// `a` and `b` the same hit to the bit, or both misses.
fn same_bits(a: &Option<crate::geom::Hit>, b: &Option<crate::geom::Hit>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => {
            let bits = |h: &crate::geom::Hit| {
                ([h.t, h.u, h.v, h.ng.x, h.ng.y, h.ng.z].map(f32::to_bits), h.geom_id, h.prim_id)
            };
            bits(a) == bits(b)
        }
        _ => false,
    }
}

/// A batch of single rays (`intersect_batch` without packets, and `intersect_each`: one
/// walker for all the rays) gives `intersect`'s hits to the bit, with both kernels: with invalid rays among
/// valid ones, after rays that overflowed the short stack and started over (the next
/// ray reuses the stack), and on an empty tree.
#[test]
fn single_ray_batches_give_the_bits_of_intersect() {
    let (shapes, bounds) = mixed_scene();
    // Rays along a stack of triangles overflow the short stack; between them, rays
    // beside the stack that do not.
    let overflow = vec![super::tests_random::triangle_stack(5_000)];
    let mut rng = crate::geom::SplitMix64(7);
    let along = super::tests_random::rays_along_stack((0..100).map(|_| (rng.next_f32() - 0.5, rng.next_f32() - 0.5)));
    let dense: Vec<Ray> = along
        .iter()
        .flat_map(|r| [*r, Ray::new(Vec3::new(3.0, 0.0, 0.5), Vec3::new(-1.0, 0.1 * rng.next_f32(), 0.0))])
        .collect();
    let cases = [
        (Bvh::build(&shapes, &BvhOptions::default()), None),
        (Bvh::build(&overflow, &BvhOptions { max_leaf_size: 1, ..BvhOptions::default() }), Some(dense)),
        (Bvh::build(&[], &BvhOptions::default()), None),
    ];
    for (mut bvh, given) in cases {
        bvh.set_packets(false);
        let rays = given.unwrap_or_else(|| {
            let mut rays = rays(&bvh, &bounds);
            rays.extend(workload::primary_rays(&bounds, 32, 32));
            rays
        });
        for kernel in [Kernel::Portable, Kernel::Avx2] {
            if !bvh.set_kernel(kernel) {
                eprintln!("NOTICE: no {kernel:?} on this CPU");
                continue;
            }
            super::traverse::RESTARTS.with(|r| r.set(0));
            let single: Vec<_> = rays.iter().map(|r| bvh.intersect(r)).collect();
            let restarts = super::traverse::RESTARTS.with(std::cell::Cell::get);
            let mut batch = vec![None; rays.len()];
            bvh.intersect_batch(&rays, &mut batch);
            for (k, s) in single.iter().enumerate() {
                assert!(same_bits(&batch[k], s), "{kernel:?}, ray {k} {:?}: {:?} vs {s:?}", rays[k], batch[k]);
            }
            // `intersect_each` takes the single rays' walker with packets on too.
            bvh.set_packets(true);
            let mut each = vec![None; rays.len()];
            bvh.intersect_each(&rays, &mut each);
            bvh.set_packets(false);
            for (k, s) in single.iter().enumerate() {
                assert!(same_bits(&each[k], s), "{kernel:?}, each, ray {k} {:?}: {:?} vs {s:?}", rays[k], each[k]);
            }
            let hits = single.iter().filter(|h| h.is_some()).count();
            eprintln!("{kernel:?}: {hits} of {} rays hit, {restarts} restarts", rays.len());
            if bvh.primitives > 0 {
                assert!(hits > rays.len() / 10, "{hits} of {}", rays.len());
            }
            if rays.len() == 400 {
                assert!(restarts > 0, "{kernel:?}: no ray overflowed the short stack");
            }
        }
    }
}
