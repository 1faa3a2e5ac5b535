//! Seeded random scenes checked against brute force.

use std::sync::Arc;

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::intersect::{Watertight, sphere};
use super::tests::{build_with, spheres};
use super::{Bvh, BvhOptions, Kernel};
use crate::accel::Accel;
use crate::geom::{Ray, Shape, TriangleMesh};

pub(super) fn vec3(rng: &mut Pcg64Mcg, lo: f32, hi: f32) -> Vec3 {
    Vec3::new(rng.random_range(lo..hi), rng.random_range(lo..hi), rng.random_range(lo..hi))
}

/// A soup of `n` triangles in `[-1, 1]³` of mixed sizes (some long slivers), with a
/// few vertices shared so that rays meet exact edges.
pub(super) fn soup(rng: &mut Pcg64Mcg, n: usize) -> TriangleMesh {
    let mut positions = Vec::with_capacity(3 * n);
    let mut indices = Vec::with_capacity(n);
    for i in 0..n {
        let c = vec3(rng, -1.0, 1.0);
        let size = if i % 10 == 0 { 1.0 } else { 0.08 };
        let base = positions.len() as u32;
        positions.push(c);
        positions.push(c + size * vec3(rng, -1.0, 1.0));
        positions.push(c + size * vec3(rng, -1.0, 1.0));
        if i % 3 == 0 && base >= 3 {
            indices.push([base, base - 2, base + 1]); // shares an edge's vertex with the previous one
        } else {
            indices.push([base, base + 1, base + 2]);
        }
    }
    TriangleMesh::new(positions, indices)
}

pub(super) fn random_scene(rng: &mut Pcg64Mcg, triangles: usize, sphere_count: usize) -> Vec<Shape> {
    let balls: Vec<(Vec3, f32)> =
        (0..sphere_count).map(|_| (vec3(rng, -1.0, 1.0), rng.random_range(0.005..0.15))).collect();
    vec![
        Shape::Triangles(Arc::new(soup(rng, triangles / 2))),
        spheres(&balls),
        Shape::Triangles(Arc::new(soup(rng, triangles - triangles / 2))),
    ]
}

/// Random rays: from outside or inside the scene, some axis-aligned, some with
/// origins on vertex coordinates (slab planes), random `[t_min, t_max]`; the
/// vertices are those of the first and the last shape when they are meshes.
pub(super) fn random_ray(rng: &mut Pcg64Mcg, shapes: &[Shape]) -> Ray {
    let mut o = vec3(rng, -1.5, 1.5);
    let mut d = vec3(rng, -1.0, 1.0);
    match rng.random_range(0..6) {
        0 => {
            // Axis-aligned.
            let axis = rng.random_range(0..3);
            let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            d = Vec3::ZERO;
            d[axis] = s;
        }
        1 => {
            // One or two zero components, origin on a vertex's coordinates.
            if let Some(Shape::Triangles(m)) = shapes.first() {
                let p = m.positions[rng.random_range(0..m.positions.len())];
                let axis = rng.random_range(0..3);
                o[axis] = p[axis];
                d[axis] = if rng.random_bool(0.5) { 0.0 } else { -0.0 };
            }
        }
        2 => {
            // Aimed at a vertex.
            if let Some(Shape::Triangles(m)) = shapes.last() {
                d = m.positions[rng.random_range(0..m.positions.len())] - o;
            }
        }
        _ => {}
    }
    let (t_min, t_max) = match rng.random_range(0..4) {
        0 => (rng.random_range(0.0..0.5), rng.random_range(0.5..3.0)),
        1 => (0.0, rng.random_range(0.0..2.0)),
        _ => (0.0, f32::INFINITY),
    };
    Ray::with_range(o, d, t_min, t_max)
}

/// The closest hit and occlusion by testing every valid primitive.
pub(super) fn brute_force(shapes: &[Shape], ray: &Ray) -> (Option<(f32, u32, u32)>, bool) {
    if !ray.is_valid() {
        return (None, false);
    }
    let wt = Watertight::new(ray.o, ray.d);
    let dd = ray.d.dot(ray.d);
    let t_max = ray.t_max.min(f32::MAX);
    let mut best: Option<(f32, u32, u32)> = None;
    let mut any = false;
    for (g, shape) in shapes.iter().enumerate() {
        let mut consider = |t: Option<f32>, i: usize| {
            if let Some(t) = t {
                any = true;
                if best.is_none_or(|(bt, _, _)| t < bt) {
                    best = Some((t, g as u32, i as u32));
                }
            }
        };
        match shape {
            Shape::Triangles(m) => {
                for i in (0..m.len()).filter(|&i| m.is_valid_triangle(i)) {
                    let v = m.triangle(i).unwrap().map(|p| p.to_array());
                    consider(wt.triangle(&v, ray.t_min, t_max).map(|h| h.0), i);
                }
            }
            Shape::Spheres(s) => {
                for (i, s) in s.iter().enumerate().filter(|(_, s)| s.is_valid()) {
                    consider(sphere(ray.o, ray.d, dd, s.center, s.radius, ray.t_min, t_max), i);
                }
            }
        }
    }
    (best, any)
}

pub(super) fn compare(bvh: &Bvh, shapes: &[Shape], rays: &[Ray]) -> usize {
    let (mut hits, mut ties) = (0, 0);
    for (k, r) in rays.iter().enumerate() {
        let (expected, occluded) = brute_force(shapes, r);
        let got = bvh.intersect(r);
        match (got, expected) {
            (None, None) => {}
            (Some(h), Some((t, g, p))) => {
                hits += 1;
                // Same t from the same primitive test; the ids may differ only in a tie
                // (two primitives at exactly that t, as at a shared vertex).
                assert_eq!(h.t, t, "ray {k} {r:?}: {h:?} vs brute force ({g}, {p})");
                if (h.geom_id, h.prim_id) != (g, p) {
                    ties += 1;
                }
                assert!((h.ng.length() - 1.0).abs() < 1e-5);
            }
            (got, expected) => panic!("ray {k} {r:?}: bvh {got:?}, brute force {expected:?}"),
        }
        assert_eq!(bvh.occluded(r), occluded, "occlusion of ray {k} {r:?}");
    }
    assert!(ties * 100 <= hits, "{ties} ties in {hits} hits");
    hits
}

#[test]
fn matches_brute_force_on_random_scenes() {
    let mut rng = Pcg64Mcg::seed_from_u64(0x5eed_b1b0);
    let shapes = random_scene(&mut rng, 3000, 200);
    let rays: Vec<Ray> = (0..10_000).map(|_| random_ray(&mut rng, &shapes)).collect();
    for options in [
        BvhOptions::default(),
        BvhOptions { bins: 2, max_leaf_size: 1, traversal_cost: 0.1, ..BvhOptions::default() },
        BvhOptions { bins: 64, max_leaf_size: 16, traversal_cost: 4.0, ..BvhOptions::default() },
        BvhOptions { bins: 32, max_leaf_size: 8, traversal_cost: 1.0, ..BvhOptions::default() },
    ] {
        let bvh = build_with(&shapes, &options);
        assert_eq!(bvh.primitives(), 3200);
        let hits = compare(&bvh, &shapes, &rays);
        assert!(hits > 3000, "only {hits} hits: the test would prove little");
    }
}

#[test]
fn parallel_build_matches_brute_force() {
    // Large enough for the parallel build path (several rayon tasks).
    let mut rng = Pcg64Mcg::seed_from_u64(77);
    let shapes = random_scene(&mut rng, 60_000, 3000);
    let bvh = build_with(&shapes, &BvhOptions::default());
    assert_eq!(bvh.primitives(), 63_000);
    let rays: Vec<Ray> = (0..500).map(|_| random_ray(&mut rng, &shapes)).collect();
    assert!(compare(&bvh, &shapes, &rays) > 250);
    // Deterministic: a second build gives the same tree.
    let again = Bvh::build(&shapes, &BvhOptions::default());
    assert_eq!((&*again.nodes, &*again.blocks), (&*bvh.nodes, &*bvh.blocks));
}

/// Every ray's closest hit and occlusion, as bits, under `kernel`.
fn trace_bits(bvh: &Bvh, kernel: Kernel, rays: &[Ray]) -> Vec<(Option<[u32; 8]>, bool)> {
    let mut bvh = bvh.clone();
    assert!(bvh.set_kernel(kernel));
    assert_eq!(bvh.kernel(), kernel);
    rays.iter()
        .map(|r| {
            let hit = bvh.intersect(r).map(|h| {
                let [x, y, z] = h.ng.to_array().map(f32::to_bits);
                [h.t.to_bits(), h.u.to_bits(), h.v.to_bits(), x, y, z, h.geom_id, h.prim_id]
            });
            (hit, bvh.occluded(r))
        })
        .collect()
}

#[test]
fn simd_kernels_match_the_portable_ones_bit_for_bit() {
    if !Kernel::Avx2.is_supported() {
        eprintln!("no AVX2 here: only the portable kernels run");
        return;
    }
    let mut rng = Pcg64Mcg::seed_from_u64(0xa5_c2);
    let shapes = random_scene(&mut rng, 4000, 100);
    let mut rays: Vec<Ray> = (0..20_000).map(|_| random_ray(&mut rng, &shapes)).collect();
    // Rays through the scene's vertices, where the exact f64 fallback and ties decide.
    if let Some(Shape::Triangles(m)) = shapes.first() {
        for p in m.positions.iter().step_by(7) {
            let o = vec3(&mut rng, -1.5, 1.5);
            rays.push(Ray::new(o, *p - o));
        }
    }
    // Leaves of one to eight blocks: odd block counts test a lone block in the 8-lane test.
    for options in [
        BvhOptions::default(),
        BvhOptions { bins: 8, max_leaf_size: 4, traversal_cost: 1.0, ..BvhOptions::default() },
        BvhOptions { bins: 32, max_leaf_size: 8, traversal_cost: 1.0, ..BvhOptions::default() },
        BvhOptions { bins: 16, max_leaf_size: 12, traversal_cost: 4.0, ..BvhOptions::default() },
        BvhOptions { bins: 64, max_leaf_size: 32, traversal_cost: 16.0, ..BvhOptions::default() },
    ] {
        let bvh = build_with(&shapes, &options);
        let portable = trace_bits(&bvh, Kernel::Portable, &rays);
        let simd = trace_bits(&bvh, Kernel::Avx2, &rays);
        let hits = portable.iter().filter(|p| p.0.is_some()).count();
        assert!(hits > rays.len() / 4, "only {hits} hits: the test would prove little");
        for (k, (p, s)) in portable.iter().zip(&simd).enumerate() {
            assert_eq!(p, s, "ray {k} {:?} with {options:?}", rays[k]);
        }
    }
}

#[test]
fn portable_kernels_match_brute_force() {
    // The default kernel is the CPU's best; this checks the portable one as well.
    let mut rng = Pcg64Mcg::seed_from_u64(0x5eed_b1b1);
    let shapes = random_scene(&mut rng, 3000, 200);
    let rays: Vec<Ray> = (0..5_000).map(|_| random_ray(&mut rng, &shapes)).collect();
    let mut bvh = build_with(&shapes, &BvhOptions::default());
    assert!(bvh.set_kernel(Kernel::Portable));
    assert!(compare(&bvh, &shapes, &rays) > 1500);
}

/// A stack of `n` triangles all crossing the z axis, at z in [0, 1): a ray along it
/// hits every box of the tree, so each node pushes all its other children and a short
/// traversal stack overflows.
pub(super) fn triangle_stack(n: usize) -> Shape {
    let mut positions = Vec::with_capacity(3 * n);
    let mut indices = Vec::with_capacity(n);
    for i in 0..n {
        let z = i as f32 / n as f32;
        let s = 1.0 + (i % 7) as f32 * 0.1;
        positions.extend([Vec3::new(-s, -s, z), Vec3::new(s, -s, z), Vec3::new(0.0, s, z)]);
        indices.push([3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
    }
    super::tests::mesh(positions, indices)
}

/// Two rays along [`triangle_stack`] from each `(x, y)`: up the z axis from below and
/// down it from above, nearly parallel to it.
pub(super) fn rays_along_stack(xy: impl IntoIterator<Item = (f32, f32)>) -> Vec<Ray> {
    xy.into_iter()
        .flat_map(|(x, y)| {
            [
                Ray::new(Vec3::new(x, y, -1.0), Vec3::new(0.01 * x, 0.01 * y, 1.0)),
                Ray::new(Vec3::new(x, y, 2.0), Vec3::new(-0.01 * y, 0.01 * x, -1.0)),
            ]
        })
        .collect()
}

#[test]
fn rays_that_overflow_the_short_stack_start_over_and_agree() {
    // The traversal starts over with the long stack.
    let shapes = vec![triangle_stack(20_000)];
    let bvh = build_with(&shapes, &BvhOptions { max_leaf_size: 1, ..BvhOptions::default() });
    let mut rng = Pcg64Mcg::seed_from_u64(0x57ac);
    let rays = rays_along_stack((0..200).map(|_| (rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3))));
    let before = super::traverse::RESTARTS.with(std::cell::Cell::get);
    assert_eq!(compare(&bvh, &shapes, &rays), rays.len());
    let restarts = super::traverse::RESTARTS.with(std::cell::Cell::get) - before;
    assert!(restarts >= rays.len(), "only {restarts} restarts: the test would prove little");
    let first = bvh.intersect(&rays[0]).expect("hit");
    assert_eq!(first.prim_id, 0);
    if Kernel::Avx2.is_supported() {
        assert_eq!(trace_bits(&bvh, Kernel::Portable, &rays), trace_bits(&bvh, Kernel::Avx2, &rays));
    }
}
