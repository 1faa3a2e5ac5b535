//! The robust ray offset of [`crate::geom::offset`] against our BVH: rays spawned from
//! hit points recomputed from the BVH's barycentrics never re-hit their own triangle
//! or sphere, at scales 10⁻⁸…10⁸, where a fixed ε fails (pbrt-v4's `Reintersect`
//! tests, shapes_test.cpp, with seeded `pExp` scales).

use std::sync::Arc;

use glam::Vec3;

use super::{Bvh, BvhOptions};
use crate::accel::Accel;
use crate::geom::offset::*;
use crate::geom::{Hit, Ray, Shape, Sphere, SplitMix64, TriangleMesh};

/// 10^U(−e, e), pbrt-v4's `pExp` (shapes_test.cpp).
fn p_exp(rng: &mut SplitMix64, e: f32) -> f32 {
    10f32.powf(-e + 2.0 * e * rng.next_f32())
}

/// A random point inside triangle `v`, hit from `o`; returns the hit and the point
/// recomputed from the backend's barycentrics, as the integrator does.
fn hit_point(bvh: &Bvh, v: &[Vec3; 3], o: Vec3, rng: &mut SplitMix64) -> Option<(Hit, Vec3, Vec3)> {
    let (mut b1, mut b2) = (rng.next_f32(), rng.next_f32());
    if b1 + b2 > 1.0 {
        (b1, b2) = (1.0 - b1, 1.0 - b2);
    }
    let target = (1.0 - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2];
    let hit = bvh.intersect(&Ray::new(o, target - o))?;
    let b = [1.0 - hit.u - hit.v, hit.u, hit.v];
    Some((hit, b[0] * v[0] + b[1] * v[1] + b[2] * v[2], triangle_point_error(b, *v)))
}

fn single_triangle(v: &[Vec3; 3]) -> Option<Bvh> {
    let mesh = TriangleMesh::new(v.to_vec(), vec![[0, 1, 2]]);
    mesh.is_valid_triangle(0).then(|| Bvh::build(&[Shape::Triangles(Arc::new(mesh))], &BvhOptions::default()))
}

/// Does the ray hit the triangle at t > 0, decided in f64 (Möller–Trumbore on the
/// exactly widened f32 inputs; its rounding is ~2⁻⁵³ of the coordinates, far below
/// the offsets tested)?
fn hits_f64(ray: &Ray, v: &[Vec3; 3]) -> bool {
    let w = |a: Vec3| glam::DVec3::new(f64::from(a.x), f64::from(a.y), f64::from(a.z));
    let (p0, p1, p2, o, d) = (w(v[0]), w(v[1]), w(v[2]), w(ray.o), w(ray.d));
    let (e1, e2) = (p1 - p0, p2 - p0);
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 {
        return false;
    }
    let tv = o - p0;
    let u = tv.dot(pv) / det;
    let qv = tv.cross(e1);
    let v = d.dot(qv) / det;
    let t = e2.dot(qv) / det;
    u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0
}

/// Scene-like triangles at every scale: a triangle of size 10^U(−3, 0.5)·s around a
/// point at distance ~s from the origin, s = 10^U(−8, 8), hit from a random origin;
/// 200 rays leave each hit point in random directions (both sides). Through the BVH,
/// none may hit its own triangle.
#[test]
fn robust_spawned_rays_never_rehit_their_triangle_at_any_scale() {
    let mut failures = Vec::new();
    let mut tested = 0;
    for i in 0..1000u64 {
        let mut rng = SplitMix64(i);
        let scale = p_exp(&mut rng, 8.0);
        let c = scale * (2.0 * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 1.0);
        let size = scale * 10f32.powf(-3.0 + 3.5 * rng.next_f32());
        let v: [Vec3; 3] = std::array::from_fn(|_| c + size * rng.unit_vector());
        let Some(bvh) = single_triangle(&v) else { continue };
        let o = c + 3.0 * scale * rng.unit_vector();
        let Some((hit, p, err)) = hit_point(&bvh, &v, o, &mut rng) else { continue };
        tested += 1;
        for j in 0..200 {
            let ray = spawn_ray(p, err, hit.ng, rng.unit_vector(), AcneMethod::Robust);
            if let Some(again) = bvh.intersect(&ray) {
                failures.push(format!("triangle {i} ray {j}: re-hit at t = {:e} ({v:?})", again.t));
            }
        }
    }
    assert!(tested > 900, "only {tested} triangles hit");
    assert!(failures.is_empty(), "{} self-intersections, first: {}", failures.len(), failures[0]);
}

/// pbrt-v4's `Triangle, Reintersect` extremes: each of the nine vertex coordinates
/// and the origin's drawn independently as 10^U(−8, 8) (positive, as `pExp` draws
/// them), so triangles span 16 orders of magnitude. The offset origin must lie
/// strictly on the ray's side of the triangle, decided in f64: no ray re-hits its
/// triangle at t > 0. (Our f32 BVH test does report hits at t ≈ 10⁻⁶ for some of
/// these slivers: it has no conservative t > δt bound like pbrt-v4's
/// `IntersectTriangle`, and its own rounding exceeds any |p|-relative offset.)
#[test]
fn robust_offset_clears_the_plane_of_extreme_triangles() {
    let mut failures = Vec::new();
    let mut tested = 0;
    for i in 0..1000u64 {
        let mut rng = SplitMix64(i);
        let pexp3 = |rng: &mut SplitMix64| Vec3::new(p_exp(rng, 8.0), p_exp(rng, 8.0), p_exp(rng, 8.0));
        let v: [Vec3; 3] = std::array::from_fn(|_| pexp3(&mut rng));
        let Some(bvh) = single_triangle(&v) else { continue };
        let o = pexp3(&mut rng);
        let Some((hit, p, err)) = hit_point(&bvh, &v, o, &mut rng) else { continue };
        tested += 1;
        for j in 0..200 {
            let ray = spawn_ray(p, err, hit.ng, rng.unit_vector(), AcneMethod::Robust);
            if hits_f64(&ray, &v) {
                failures.push(format!("triangle {i} ray {j}: origin {:?} not clear of {v:?}", ray.o));
            }
        }
    }
    assert!(tested > 900, "only {tested} triangles hit");
    assert!(failures.is_empty(), "{} self-intersections, first: {}", failures.len(), failures[0]);
}

/// The lecture's ε offset is not scale-invariant: at coordinates ~10⁴ a fixed
/// ε = 10⁻⁵ is below the hit point's rounding error and rays re-hit (acne).
#[test]
fn fixed_epsilon_fails_at_large_scale() {
    let mut rehits = 0;
    for i in 0..200u64 {
        let mut rng = SplitMix64(i);
        let c = Vec3::new(1e4, 2e4, -3e4);
        let v: [Vec3; 3] = std::array::from_fn(|_| c + 100.0 * rng.unit_vector());
        let Some(bvh) = single_triangle(&v) else { continue };
        let Some((hit, p, err)) = hit_point(&bvh, &v, c + 500.0 * rng.unit_vector(), &mut rng) else { continue };
        for _ in 0..50 {
            let ray = spawn_ray(p, err, hit.ng, rng.unit_vector(), AcneMethod::Epsilon(1e-5));
            rehits += usize::from(bvh.intersect(&ray).is_some());
        }
    }
    assert!(rehits > 100, "expected acne with ε = 1e-5 at 10⁴, got {rehits} re-hits");
}

/// Spheres of radius r = 10^U(−4, 4) (pbrt's `FullSphere, Reintersect` range),
/// centred up to 100·r from the origin in a random direction: the hit point
/// reprojected onto the sphere, rays leaving outward never hit the sphere; rays
/// going inward hit the far side, at more than half the chord 2r·cosθ, not at
/// t ≈ 0. (W&B's offset is relative to |p|, so a sphere far smaller than its
/// distance from the origin, r ≪ 10⁻³·|c|, is only a few ulps thick and cannot be
/// rendered robustly; and within 1/32 of the origin the fixed 1/65536 offset is a
/// visible fraction of sub-millimetre radii: the chord shortens by up to ~15% at
/// r = 10⁻⁴.)
#[test]
fn robust_spawned_rays_leave_spheres_cleanly() {
    for i in 0..400u64 {
        let mut rng = SplitMix64(1000 + i);
        let radius = p_exp(&mut rng, 4.0);
        let center = radius * 100.0 * rng.next_f32() * rng.unit_vector();
        let sphere = Sphere { center, radius };
        let bvh = Bvh::build(&[Shape::Spheres(Arc::new(vec![sphere]))], &BvhOptions::default());
        let o = center + radius * (2.0 + 10.0 * rng.next_f32()) * rng.unit_vector();
        let d = center - o + 0.5 * radius * rng.unit_vector();
        let Some(hit) = bvh.intersect(&Ray::new(o, d)) else { continue };
        // Reprojected onto the sphere, as the integrator does: p = c + r·n.
        let n = ((o - center) + hit.t * d).normalize();
        let p = center + radius * n;
        for j in 0..100 {
            let w = rng.unit_vector();
            let ray = spawn_ray(p, sphere_point_error(center, radius, n), hit.ng, w, AcneMethod::Robust);
            let again = bvh.intersect(&ray);
            let cos = w.dot(n);
            if cos > 0.0 {
                assert!(again.is_none(), "sphere {i} ray {j}: outward ray re-hit at t = {:e}", again.unwrap().t);
            } else if cos < -0.1 {
                let t = again.map_or(0.0, |h| h.t);
                assert!(t > radius * (-cos), "sphere {i} ray {j}: inward ray hit at {t:e}, r = {radius:e}");
            }
        }
    }
}
