//! Unit tests with analytic answers: single primitives, closed meshes, degenerate input.
//!
//! Hits are compared bit for bit here, unlike Embree's: our BVH's arithmetic is plain
//! IEEE f32 in a fixed order (Rust neither reorders nor contracts float operations),
//! and its portable and AVX2 kernels give the same bits (`tests_random.rs` checks
//! that), so the answers are the same on every x86-64 CPU and with `SNELL_NO_SIMD=1`.

use std::sync::Arc;

use glam::Vec3;

use super::{Block, Bvh, BvhOptions, LANES, MAX_DEPTH, SpatialSplits, WideNode};
use crate::accel::{Accel, Backend};
use crate::geom::{Ray, Shape, Sphere, TriangleMesh};

pub(super) fn mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Shape {
    Shape::Triangles(Arc::new(TriangleMesh::new(positions, indices)))
}

pub(super) fn spheres(s: &[(Vec3, f32)]) -> Shape {
    Shape::Spheres(Arc::new(s.iter().map(|&(center, radius)| Sphere { center, radius }).collect()))
}

/// Builds with `options` and checks the tree's invariants.
pub(super) fn build_with(shapes: &[Shape], options: &BvhOptions) -> Bvh {
    let bvh = Bvh::build(shapes, options);
    bvh.validate().unwrap_or_else(|e| panic!("invalid BVH: {e}"));
    bvh
}

/// Spatial splits wherever they may be tried, with a large budget (tests).
pub(super) const EAGER: SpatialSplits = SpatialSplits { alpha: 0.0, duplication: 1.0, bins: 8 };

/// Builds with `options` and `spatial` and checks the tree's invariants.
pub(super) fn build_spatial_with(shapes: &[Shape], options: &BvhOptions, spatial: &SpatialSplits) -> Bvh {
    let bvh = Bvh::build_spatial(shapes, options, spatial);
    bvh.validate().unwrap_or_else(|e| panic!("invalid BVH: {e}"));
    bvh
}

pub(super) fn build(shapes: &[Shape]) -> Bvh {
    build_with(shapes, &BvhOptions::default())
}

fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
    Ray::new(Vec3::from(o), Vec3::from(d))
}

fn unit_triangle() -> Vec<Shape> {
    vec![mesh(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]])]
}

#[test]
fn single_triangle_hit_is_exact() {
    let bvh = build(&unit_triangle());
    let hit = bvh.intersect(&ray([0.25, 0.5, 2.0], [0.0, 0.0, -1.0])).expect("hit");
    assert_eq!((hit.t, hit.u, hit.v), (2.0, 0.25, 0.5));
    assert_eq!(hit.ng, Vec3::Z);
    assert_eq!((hit.geom_id, hit.prim_id), (0, 0));
    // From behind: no culling, same normal.
    let hit = bvh.intersect(&ray([0.125, 0.75, -3.0], [0.0, 0.0, 2.0])).expect("back-face hit");
    assert_eq!((hit.t, hit.u, hit.v), (1.5, 0.125, 0.75));
    assert_eq!(hit.ng, Vec3::Z);
    assert!(bvh.occluded(&ray([0.125, 0.75, -3.0], [0.0, 0.0, 2.0])));
}

#[test]
fn oblique_triangle_hit_matches_analytic_values() {
    let (p0, p1, p2) = (Vec3::new(1.0, -2.0, 3.0), Vec3::new(4.0, 0.5, 2.0), Vec3::new(-1.0, 3.0, 5.0));
    let bvh = build(&[mesh(vec![p0, p1, p2], vec![[0, 1, 2]])]);
    let (u, v) = (0.3f32, 0.45f32);
    let target = (1.0 - u - v) * p0 + u * p1 + v * p2;
    let o = Vec3::new(-7.0, 5.0, -9.0);
    let hit = bvh.intersect(&Ray::new(o, (target - o) * 0.5)).expect("hit");
    assert!((hit.t - 2.0).abs() < 1e-5, "t = {}", hit.t);
    assert!((hit.u - u).abs() < 1e-5 && (hit.v - v).abs() < 1e-5, "u, v = {}, {}", hit.u, hit.v);
    let ng = (p1 - p0).cross(p2 - p0).normalize();
    assert!((hit.ng - ng).length() < 1e-6);
}

#[test]
fn rays_just_outside_each_edge_miss() {
    let bvh = build(&unit_triangle());
    let e = 1e-6;
    let down = [0.0, 0.0, -1.0];
    for (outside, inside) in [
        ([0.5, -e, 1.0], [0.5, e, 1.0]),                    // edge p0–p1 (y = 0)
        ([-e, 0.5, 1.0], [e, 0.5, 1.0]),                    // edge p0–p2 (x = 0)
        ([0.5 + e, 0.5 + e, 1.0], [0.5 - e, 0.5 - e, 1.0]), // edge p1–p2 (x + y = 1)
        ([-e, -e, 1.0], [e, e, 1.0]),                       // vertex p0
    ] {
        assert_eq!(bvh.intersect(&ray(outside, down)), None, "{outside:?} should miss");
        assert!(!bvh.occluded(&ray(outside, down)));
        assert!(bvh.intersect(&ray(inside, down)).is_some(), "{inside:?} should hit");
    }
}

#[test]
fn hits_respect_the_ray_range() {
    let bvh = build(&unit_triangle());
    let (o, d) = (Vec3::new(0.25, 0.25, 2.0), Vec3::new(0.0, 0.0, -1.0));
    assert!(bvh.intersect(&Ray::with_range(o, d, 0.0, 2.0)).is_some());
    assert!(bvh.intersect(&Ray::with_range(o, d, 2.0, 2.0)).is_some());
    assert!(bvh.intersect(&Ray::with_range(o, d, 0.0, 1.999_999)).is_none());
    assert!(bvh.intersect(&Ray::with_range(o, d, 2.000_001, 9.0)).is_none());
    assert!(!bvh.occluded(&Ray::with_range(o, d, 0.0, 1.999_999)));
    assert!(bvh.occluded(&Ray::with_range(o, d, 1.5, 2.5)));
}

#[test]
fn sphere_hits_near_root_from_outside_and_far_root_from_inside() {
    let c = Vec3::new(1.0, -2.0, 0.5);
    let bvh = build(&[spheres(&[(c, 2.0)])]);
    let hit = bvh.intersect(&Ray::new(c + Vec3::new(0.0, 0.0, -5.0), Vec3::Z)).expect("outside hit");
    assert_eq!(hit.t, 3.0);
    assert_eq!((hit.u, hit.v), (0.0, 0.0));
    assert!((hit.ng - Vec3::NEG_Z).length() < 1e-6);
    // Non-unit direction: t in units of d.
    let hit = bvh.intersect(&Ray::new(c + Vec3::new(0.0, 0.0, -5.0), Vec3::new(0.0, 0.0, 2.0))).expect("hit");
    assert_eq!(hit.t, 1.5);
    // From inside: the exit point, outward normal.
    let hit = bvh.intersect(&Ray::new(c, Vec3::X)).expect("inside hit");
    assert_eq!(hit.t, 2.0);
    assert!((hit.ng - Vec3::X).length() < 1e-6);
    // t_min past the near root: the far root.
    let r = Ray::with_range(c + Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 3.5, f32::INFINITY);
    assert_eq!(bvh.intersect(&r).map(|h| h.t), Some(7.0));
    // t_max before the near root: nothing.
    assert!(bvh.intersect(&Ray::with_range(c + Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 0.0, 2.9)).is_none());
}

#[test]
fn sphere_tangent_and_miss_cases() {
    let bvh = build(&[spheres(&[(Vec3::ZERO, 1.0)])]);
    let grazing = |x: f32| Ray::new(Vec3::new(x, 0.0, -3.0), Vec3::Z);
    assert!(bvh.intersect(&grazing(1.0 + 1e-5)).is_none());
    assert!(!bvh.occluded(&grazing(1.0 + 1e-5)));
    let h = bvh.intersect(&grazing(1.0 - 1e-4)).expect("just inside the silhouette");
    assert!((h.t - 3.0).abs() < 0.02);
    // Pointing away, and behind the origin.
    assert!(bvh.intersect(&Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::NEG_Z)).is_none());
    assert!(bvh.intersect(&Ray::new(Vec3::new(0.0, 5.0, 0.0), Vec3::X)).is_none());
}

#[test]
fn tiny_distant_sphere_hits_at_the_right_distance() {
    let c = Vec3::new(1.0e4, -1.0e4, 1.0e4);
    let r = 1.0e-4;
    let bvh = build(&[spheres(&[(c, r)])]);
    // From the world origin, aimed at the center (d = c exactly).
    let hit = bvh.intersect(&Ray::new(Vec3::ZERO, c)).expect("hit from afar");
    let expected = 1.0 - f64::from(r) / f64::from(c.length());
    assert!(((f64::from(hit.t) - expected) / expected).abs() < 1e-4, "t = {}", hit.t);
    // From nearby, axis-aligned.
    let hit = bvh.intersect(&Ray::new(c + Vec3::Z, Vec3::NEG_Z)).expect("hit from near");
    assert!(((hit.t - (1.0 - r)) / (1.0 - r)).abs() < 1e-4, "t = {}", hit.t);
    assert!((hit.ng - Vec3::Z).length() < 1e-3, "ng = {}", hit.ng);
    // From far along an axis.
    let hit = bvh.intersect(&Ray::new(c - Vec3::new(2.0e4, 0.0, 0.0), Vec3::X)).expect("hit along x");
    assert!(((hit.t - 2.0e4) / 2.0e4).abs() < 1e-4);
    // Passing 3r beside it (coordinates near 1e4 cannot hold offsets of r: tilt instead).
    assert!(bvh.intersect(&Ray::new(c + Vec3::Z, Vec3::new(0.0, 3.0 * r, -1.0))).is_none());
    assert!(bvh.intersect(&Ray::new(c + Vec3::Z, Vec3::new(0.0, 0.5 * r, -1.0))).is_some());
}

/// A closed cube `[-1, 1]³` of `n × n` grid squares per face, two triangles each.
/// Vertices are computed per face but land on identical floats where faces meet.
pub(super) fn cube_grid(n: u32, center: Vec3) -> TriangleMesh {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    let coord = |i: u32| center + Vec3::splat(i as f32 * (2.0 / n as f32) - 1.0);
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let base = positions.len() as u32;
            for i in 0..=n {
                for j in 0..=n {
                    let (a, b) = (coord(i), coord(j));
                    let mut p = [0.0; 3];
                    p[axis] = center[axis] + side;
                    p[(axis + 1) % 3] = a[(axis + 1) % 3];
                    p[(axis + 2) % 3] = b[(axis + 2) % 3];
                    positions.push(Vec3::from(p));
                }
            }
            let at = |i: u32, j: u32| base + i * (n + 1) + j;
            for i in 0..n {
                for j in 0..n {
                    indices.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                    indices.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
        }
    }
    TriangleMesh::new(positions, indices)
}

/// Rays from `origins` aimed exactly at every vertex and every edge midpoint of
/// `mesh`: none may escape.
fn assert_watertight(mesh: &TriangleMesh, origins: &[Vec3]) {
    let shapes = [Shape::Triangles(Arc::new(mesh.clone()))];
    let small = BvhOptions { max_leaf_size: 1, bins: 4, ..BvhOptions::default() };
    for (options, spatial) in [
        (BvhOptions::default(), SpatialSplits::OFF),
        (small.clone(), SpatialSplits::OFF),
        (BvhOptions::default(), EAGER),
        (small, EAGER),
    ] {
        let bvh = build_spatial_with(&shapes, &options, &spatial);
        let mut targets: Vec<Vec3> = mesh.positions.clone();
        for t in &mesh.indices {
            for k in 0..3 {
                let (a, b) = (mesh.positions[t[k] as usize], mesh.positions[t[(k + 1) % 3] as usize]);
                targets.push((a + b) * 0.5);
            }
        }
        let mut escapes = 0;
        let mut rays = 0;
        for &o in origins {
            for &target in &targets {
                let r = Ray::new(o, target - o);
                rays += 1;
                if bvh.intersect(&r).is_none() || !bvh.occluded(&r) {
                    escapes += 1;
                }
            }
        }
        assert_eq!(escapes, 0, "{escapes} of {rays} rays escaped ({options:?}, {spatial:?})");
    }
}

#[test]
fn icosphere_is_watertight() {
    let center = Vec3::new(0.3, -0.2, 0.1);
    let sphere = crate::geom::shape::generate::icosphere(center, 1.5, 4);
    let origins = [center, center + Vec3::new(0.2, 0.1, -0.3), center + Vec3::new(-0.7, 0.4, 0.5)];
    assert_watertight(&sphere, &origins);
}

#[test]
fn cube_grid_is_watertight() {
    // From the center, rays toward grid vertices hit exact edges and the cube's corners.
    let center = Vec3::new(0.5, 0.25, -0.75);
    let cube = cube_grid(8, center);
    let origins = [center, center + Vec3::new(0.1, -0.3, 0.45), center + Vec3::new(0.5, 0.5, 0.0)];
    assert_watertight(&cube, &origins);
}

#[test]
fn degenerate_input_is_skipped() {
    let nan = Vec3::new(f32::NAN, 0.0, 0.0);
    let inf = Vec3::new(0.0, f32::INFINITY, 0.0);
    let positions = vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
        nan,
        inf,
        Vec3::new(1.0, 1.0, 0.0),
    ];
    let indices = vec![
        [3, 1, 2], // NaN vertex
        [0, 4, 2], // Inf vertex
        [0, 1, 9], // index out of range
        [0, 0, 2], // repeated vertex: zero area
        [0, 5, 5], // zero area
        [1, 5, 2], // the one valid triangle
        [0, 1, 5], // valid too
    ];
    let tri_mesh = TriangleMesh::new(positions.clone(), indices.clone());
    let valid: Vec<usize> = (0..indices.len()).filter(|&i| tri_mesh.is_valid_triangle(i)).collect();
    assert_eq!(valid, [5, 6]);
    let shapes = [
        mesh(Vec::new(), Vec::new()),
        mesh(positions, indices),
        spheres(&[
            (nan, 1.0),
            (Vec3::ZERO, f32::NAN),
            (Vec3::ZERO, -1.0),
            (Vec3::ZERO, 0.0),
            (Vec3::ZERO, f32::INFINITY),
            (Vec3::splat(f32::MAX), f32::MAX),
            (Vec3::new(5.0, 0.0, 0.0), 0.5),
        ]),
        spheres(&[]),
    ];
    let bvh = build(&shapes);
    assert_eq!(bvh.info().primitives, 3);
    // A fan of rays over the whole area hits only the valid primitives.
    for i in 0..=60 {
        for j in 0..=60 {
            let o = Vec3::new(-2.0 + i as f32 * 0.125, -2.0 + j as f32 * 0.0625, 3.0);
            for d in [Vec3::NEG_Z, Vec3::new(0.3, 0.1, -1.0)] {
                if let Some(h) = bvh.intersect(&Ray::new(o, d)) {
                    let ok = (h.geom_id == 1 && (h.prim_id == 5 || h.prim_id == 6)) || (h.geom_id, h.prim_id) == (2, 6);
                    assert!(ok, "hit invalid primitive {h:?}");
                    assert!(h.t.is_finite() && h.ng.is_finite());
                }
            }
        }
    }
    assert_eq!(bvh.intersect(&ray([5.0, 0.0, 3.0], [0.0, 0.0, -1.0])).map(|h| (h.geom_id, h.prim_id)), Some((2, 6)));
}

#[test]
fn empty_scenes_build_and_miss() {
    let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    for shapes in [vec![], vec![mesh(Vec::new(), Vec::new()), spheres(&[])]] {
        let bvh = build(&shapes);
        assert_eq!(bvh.intersect(&r), None);
        assert!(!bvh.occluded(&r));
        let info = bvh.info();
        assert_eq!((info.backend, info.primitives), (Backend::Bvh, 0));
        assert_eq!(bvh.depth(), 0);
    }
}

#[test]
fn invalid_rays_miss() {
    let bvh = build(&[spheres(&[(Vec3::ZERO, 1.0)]), mesh(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]])]);
    let (o, d) = (Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
    assert!(bvh.intersect(&Ray::new(o, d)).is_some());
    let nan = f32::NAN;
    for r in [
        Ray::new(Vec3::new(nan, 0.0, -5.0), d),
        Ray::new(o, Vec3::new(0.0, nan, 1.0)),
        Ray::new(o, Vec3::ZERO),
        Ray::new(Vec3::new(0.0, f32::INFINITY, -5.0), d),
        Ray::new(o, Vec3::new(0.0, 0.0, f32::INFINITY)),
        Ray::with_range(o, d, 3.0, 2.0),
        Ray::with_range(o, d, -1.0, 10.0),
        Ray::with_range(o, d, nan, 10.0),
        Ray::with_range(o, d, 0.0, nan),
    ] {
        assert_eq!(bvh.intersect(&r), None, "{r:?}");
        assert!(!bvh.occluded(&r), "{r:?}");
    }
}

#[test]
fn axis_aligned_rays_hit() {
    // Rays along ±x, ±y, ±z from origins on the boxes' planes (0·∞ in the slab test).
    let cube = cube_grid(4, Vec3::ZERO);
    let bvh = build(&[Shape::Triangles(Arc::new(cube)), spheres(&[(Vec3::new(3.0, 0.0, 0.0), 0.5)])]);
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut d = [0.0; 3];
            d[axis] = sign;
            for (a, b) in [(0.0, 0.0), (0.5, -0.5), (1.0, 0.25), (-1.0, -1.0), (0.3, 1.0)] {
                let mut o = [0.0; 3];
                o[(axis + 1) % 3] = a;
                o[(axis + 2) % 3] = b;
                let h = bvh.intersect(&ray(o, d)).unwrap_or_else(|| panic!("miss from {o:?} along {d:?}"));
                assert_eq!(h.t, 1.0, "from {o:?} along {d:?}");
                assert!(bvh.occluded(&ray(o, d)));
            }
        }
    }
    // The sphere, along -x from outside, with negative zero components.
    let h = bvh.intersect(&ray([10.0, 0.0, 0.0], [-1.0, -0.0, 0.0])).expect("sphere hit");
    assert_eq!((h.t, h.geom_id), (6.5, 1));
    let h = bvh.intersect(&ray([10.0, 0.0, 0.0], [-1.0, 0.0, -0.0])).expect("sphere hit");
    assert_eq!((h.t, h.geom_id), (6.5, 1));
}

#[test]
fn coincident_centroids_and_odd_options_build() {
    // 300 copies of one triangle and its rotations about the centroid: binning finds
    // no plane, so the builder falls back to median splits.
    let tri = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(3.0, 0.0, 0.0), Vec3::new(0.0, 3.0, 0.0)];
    let tri2 = [Vec3::new(3.0, 3.0, 0.0), Vec3::new(0.0, 3.0, 0.0), Vec3::new(3.0, 0.0, 0.0)];
    let mut positions = Vec::new();
    for k in 0..300 {
        positions.extend(if k % 2 == 0 { tri } else { tri2 });
    }
    let indices = (0..300).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
    let shapes = [mesh(positions, indices)];
    for options in [
        BvhOptions::default(),
        BvhOptions { bins: 0, max_leaf_size: 0, traversal_cost: f32::NAN, spatial: SpatialSplits::OFF },
        BvhOptions { bins: 1000, max_leaf_size: 1000, traversal_cost: -1.0, spatial: SpatialSplits::OFF },
    ] {
        let bvh = build_with(&shapes, &options);
        assert_eq!(bvh.primitives(), 300);
        assert!(bvh.depth() < MAX_DEPTH);
        assert!(bvh.intersect(&ray([1.0, 1.0, 1.0], [0.0, 0.0, -1.0])).is_some());
    }
}

#[test]
fn pathological_distribution_builds_a_deep_valid_tree() {
    // Spheres at x = 2⁻ⁱ with two bins: SAH splits peel off one or two spheres at a
    // time, so the tree gets deep (the builder's own test checks the limit itself).
    let balls: Vec<(Vec3, f32)> = (0..140).map(|i| (Vec3::new(0.5f32.powi(i), 0.0, 0.0), 0.5f32.powi(i + 2))).collect();
    let shapes = [spheres(&balls)];
    let bvh = build_with(&shapes, &BvhOptions { bins: 2, max_leaf_size: 1, ..BvhOptions::default() });
    assert_eq!(bvh.primitives(), 140);
    assert!(bvh.depth() > 60 && bvh.depth() < MAX_DEPTH, "depth {}", bvh.depth());
    for (i, &(c, r)) in balls.iter().enumerate().step_by(7) {
        let h = bvh.intersect(&Ray::new(c + Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z)).expect("hit");
        assert_eq!(h.prim_id, i as u32);
        assert!((h.t - (1.0 - r)).abs() <= 1e-6, "sphere {i}: t = {}", h.t);
    }
}

#[test]
fn info_reports_the_build() {
    let cube = cube_grid(16, Vec3::ZERO);
    let n = cube.len();
    let bvh = build(&[Shape::Triangles(Arc::new(cube)), spheres(&[(Vec3::ZERO, 0.5)])]);
    let info = bvh.info();
    assert_eq!(info.backend, Backend::Bvh);
    assert_eq!(info.primitives, n + 1);
    assert!(bvh.block_count() >= (n + 1).div_ceil(LANES));
    assert!(info.memory_bytes >= bvh.block_count() * size_of::<Block>() + bvh.node_count() * size_of::<WideNode>());
    assert!(info.build_seconds > 0.0 && info.build_seconds < 10.0);
}
