//! Spatial splits: trees against brute force on random and adversarial input,
//! the duplication bound, and the clipping of triangles to slabs.

use std::sync::Arc;

use glam::{Vec3, Vec3A};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::node::{BoxA, Ref};
use super::spatial::clip;
use super::tests::{EAGER, build_spatial_with, mesh, spheres};
use super::tests_random::{brute_force, compare, random_ray, random_scene, vec3};
use super::{Bvh, BvhOptions, LANES, SpatialSplits};
use crate::accel::Accel;
use crate::geom::{Ray, Shape, TriangleMesh};

/// Primitives stored in the leaves, counting each leaf's copy.
fn stored(bvh: &Bvh) -> usize {
    bvh.blocks.iter().map(|b| (0..LANES).filter(|&l| !b.is_padding(l)).count()).sum()
}

/// `n` triangles in `[-1, 1]³`, every `long`-th a long thin one criss-crossing
/// the cube (the others small): the object split's children overlap badly, which
/// is where spatial splits help.
fn slivers(rng: &mut Pcg64Mcg, n: usize, long: usize) -> TriangleMesh {
    let mut positions = Vec::with_capacity(3 * n);
    for i in 0..n {
        let a = vec3(rng, -1.0, 1.0);
        let b = if i % long == 0 { vec3(rng, -1.0, 1.0) } else { a + 0.05 * vec3(rng, -1.0, 1.0) };
        positions.extend([a, b, a + 0.01 * vec3(rng, -1.0, 1.0)]);
    }
    let indices = (0..n as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    TriangleMesh::new(positions, indices)
}

#[test]
fn spatial_trees_match_brute_force_on_random_scenes() {
    let mut rng = Pcg64Mcg::seed_from_u64(0x5bf4);
    let shapes = random_scene(&mut rng, 3000, 200);
    let rays: Vec<Ray> = (0..10_000).map(|_| random_ray(&mut rng, &shapes)).collect();
    for options in [
        BvhOptions::default(),
        BvhOptions { bins: 2, max_leaf_size: 1, traversal_cost: 0.1, ..BvhOptions::default() },
        BvhOptions { bins: 32, max_leaf_size: 8, traversal_cost: 1.0, ..BvhOptions::default() },
    ] {
        for spatial in [SpatialSplits::ON, EAGER] {
            let bvh = build_spatial_with(&shapes, &options, &spatial);
            assert_eq!(bvh.primitives(), 3200);
            let hits = compare(&bvh, &shapes, &rays);
            assert!(hits > 3000, "only {hits} hits: the test would prove little");
        }
    }
}

#[test]
fn slivers_are_split_within_the_budget_and_match_brute_force() {
    let mut rng = Pcg64Mcg::seed_from_u64(9);
    let shapes = vec![Shape::Triangles(Arc::new(slivers(&mut rng, 4000, 10)))];
    let rays: Vec<Ray> = (0..4000).map(|_| random_ray(&mut rng, &shapes)).collect();
    let plain = build_spatial_with(&shapes, &BvhOptions::default(), &SpatialSplits::OFF);
    assert_eq!(stored(&plain), 4000);
    for duplication in [0.05, 0.3, 1.0] {
        let spatial = SpatialSplits { alpha: 1e-5, duplication, bins: 32 };
        let bvh = build_spatial_with(&shapes, &BvhOptions::default(), &spatial);
        let n = stored(&bvh);
        // Pieces merged in a leaf count once, so the leaves never hold more than the budget.
        assert!(n > 4000 && n as f32 <= 4000.0 * (1.0 + duplication), "{n} stored for {duplication}");
        assert!(compare(&bvh, &shapes, &rays) > 500);
    }
}

#[test]
fn parallel_spatial_build_matches_brute_force_and_is_deterministic() {
    let mut rng = Pcg64Mcg::seed_from_u64(78);
    let mut shapes = random_scene(&mut rng, 40_000, 2000);
    shapes.push(Shape::Triangles(Arc::new(slivers(&mut rng, 20_000, 10))));
    let bvh = build_spatial_with(&shapes, &BvhOptions::default(), &SpatialSplits::ON);
    assert_eq!(bvh.primitives(), 62_000);
    assert!(stored(&bvh) > 62_000);
    let rays: Vec<Ray> = (0..500).map(|_| random_ray(&mut rng, &shapes)).collect();
    assert!(compare(&bvh, &shapes, &rays) > 250);
    let again = Bvh::build_spatial(&shapes, &BvhOptions::default(), &SpatialSplits::ON);
    assert_eq!((&*again.nodes, &*again.blocks), (&*bvh.nodes, &*bvh.blocks));
}

#[test]
fn degenerate_input_builds_with_spatial_splits() {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    // The same big triangle 500 times, a flat sheet of slivers, coincident spheres
    // and nothing at all: every build terminates and is valid.
    let same = mesh(vec![Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 4.0, 0.0)], vec![[0, 1, 2]; 500]);
    let mut flat = slivers(&mut rng, 2000, 1);
    flat.positions.iter_mut().for_each(|p| p.z = 0.25);
    let flat = Shape::Triangles(Arc::new(flat));
    let balls = spheres(&[(Vec3::ONE, 0.5); 300]);
    for (k, shapes) in [vec![same], vec![flat], vec![balls], vec![]].into_iter().enumerate() {
        let rays: Vec<Ray> = (0..500).map(|_| random_ray(&mut rng, &shapes)).collect();
        for options in [
            BvhOptions::default(),
            BvhOptions { bins: 2, max_leaf_size: 1, traversal_cost: 0.0, ..BvhOptions::default() },
        ] {
            for sp in [SpatialSplits::OFF, EAGER] {
                let bvh = build_spatial_with(&shapes, &options, &sp);
                // The copies of one triangle all tie, so only distances and occlusion compare.
                for r in &rays {
                    let (expected, occluded) = brute_force(&shapes, r);
                    let (got, want) = (bvh.intersect(r).map(|h| h.t), expected.map(|e| e.0));
                    if k == 1 {
                        // Overlapping coplanar slivers: their distances differ in the last
                        // bits and a box may cull the nearest by one ulp, with or without
                        // spatial splits.
                        let close = |a: f32, b: f32| (a - b).abs() <= 4.0 * f32::EPSILON * b.abs();
                        assert!(got.is_some() == want.is_some() && got.zip(want).is_none_or(|(a, b)| close(a, b)));
                    } else {
                        assert_eq!(got, want, "{sp:?} {r:?}");
                    }
                    assert_eq!(bvh.occluded(r), occluded, "{r:?}");
                }
            }
        }
    }
}

fn box_of(points: &[Vec3A]) -> BoxA {
    points.iter().fold(BoxA::EMPTY, |b, &p| b.grow(p))
}

#[test]
fn clipping_bounds_the_triangles_part_in_the_slab() {
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for _ in 0..2000 {
        let v = [0; 3].map(|_| Vec3A::from(vec3(&mut rng, -3.0, 3.0)));
        let b = box_of(&v);
        let r = Ref { bounds: b, geom_id: 0, prim_id: 0, sphere: false };
        let axis = rng.random_range(0..3);
        let (lo, hi) = (b.min[axis], b.max[axis]);
        let plane = rng.random_range(lo..=hi);
        let left = clip(&r, Some(&v), axis, f32::NEG_INFINITY, plane);
        let right = clip(&r, Some(&v), axis, plane, f32::INFINITY);
        // Both halves stay in the box and on their side, and together cover it.
        for h in [left, right] {
            assert!(h.min.cmpge(b.min).all() && h.max.cmple(b.max).all());
        }
        assert!(left.max[axis] <= plane && right.min[axis] >= plane);
        assert_eq!(left.union(right), b);
        // Points sampled on the triangle lie in the half of their side.
        for _ in 0..20 {
            let (s, t) = (rng.random::<f32>(), rng.random::<f32>());
            let (s, t) = if s + t > 1.0 { (1.0 - s, 1.0 - t) } else { (s, t) };
            let p = v[0] + (v[1] - v[0]) * s + (v[2] - v[0]) * t;
            let p = p.clamp(b.min, b.max);
            let h = if p[axis] <= plane { left } else { right };
            let slack = (p.abs() + Vec3A::ONE) * 1e-5;
            assert!(p.cmpge(h.min - slack).all() && p.cmple(h.max + slack).all(), "{p} outside {h:?}");
        }
    }
    // A triangle that misses the slab, and a sphere's box cut by one.
    let v = [Vec3A::ZERO, Vec3A::X, Vec3A::Y];
    let r = Ref { bounds: box_of(&v), geom_id: 0, prim_id: 0, sphere: false };
    assert_eq!(clip(&r, Some(&v), 2, 1.0, 2.0), BoxA::EMPTY);
    let cut = clip(&r, None, 0, 0.25, 0.5);
    assert_eq!((cut.min.x, cut.max.x, cut.max.y), (0.25, 0.5, 1.0));
}

#[test]
fn spatial_and_plain_trees_give_the_same_hits() {
    // The plain tree is the one the Embree agreement tests check: on a closed
    // mesh plus slivers, spatial splits change no hit (ids may differ only in a
    // tie at exactly the same distance, as at a shared edge).
    let mut rng = Pcg64Mcg::seed_from_u64(21);
    let shapes = vec![
        Shape::Triangles(Arc::new(crate::geom::shape::generate::icosphere(Vec3::new(0.1, 0.2, -0.1), 0.8, 4))),
        Shape::Triangles(Arc::new(slivers(&mut rng, 3000, 10))),
    ];
    let plain = build_spatial_with(&shapes, &BvhOptions::default(), &SpatialSplits::OFF);
    let rays: Vec<Ray> = (0..20_000).map(|_| random_ray(&mut rng, &shapes)).collect();
    for spatial in [SpatialSplits::ON, EAGER] {
        let bvh = build_spatial_with(&shapes, &BvhOptions::default(), &spatial);
        assert!(stored(&bvh) > stored(&plain));
        let (mut hits, mut ties) = (0, 0);
        for r in &rays {
            let (a, b) = (bvh.intersect(r), plain.intersect(r));
            assert_eq!(bvh.occluded(r), plain.occluded(r), "{r:?}");
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert_eq!(a.t.to_bits(), b.t.to_bits(), "{r:?}");
                    if (a.geom_id, a.prim_id) == (b.geom_id, b.prim_id) {
                        assert_eq!((a.u.to_bits(), a.v.to_bits(), a.ng), (b.u.to_bits(), b.v.to_bits(), b.ng));
                    } else {
                        ties += 1;
                    }
                }
                (a, b) => panic!("{r:?}: {a:?} against {b:?}"),
            }
        }
        assert!(hits > 5000 && ties * 100 < hits, "{hits} hits, {ties} ties");
    }
}
