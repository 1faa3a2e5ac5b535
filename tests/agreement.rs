//! Embree and our BVH must answer the same: for seeded rays of several kinds, on the
//! 871k-triangle dragon and on generated meshes, both report the same hit or miss,
//! the same primitive, and the same t to a tight relative tolerance.
//!
//! Where two triangles share the hit point (an edge or vertex), either is a correct
//! closest hit, so a different primitive at the same t (within the tolerance) counts
//! as a tie, not as a disagreement.

use std::sync::Arc;

use glam::Vec3;
use snell::accel::{Accel, Hit, workload};
use snell::geom::{Aabb, Ray, SplitMix64};
use snell::scene::{Shape, Sphere, TriangleMesh, generate};

use crate::util;

/// Relative tolerance on t. Embree (Plücker test in robust mode, Möller-style
/// otherwise) and our watertight test (Woop et al. 2013) round differently; both
/// are within a few ulps of the exact t for well-conditioned hits.
const T_REL_TOL: f32 = 1e-4;

#[derive(Debug, Default)]
struct Report {
    hits: usize,
    hit_miss: usize,
    prim: usize,
    ties: usize,
    t: usize,
    max_rel_t: f32,
}

fn compare(a: &dyn Accel, b: &dyn Accel, rays: &[Ray]) -> Report {
    let answers = |accel: &dyn Accel| -> Vec<Option<Hit>> {
        util::on_render_threads(|| {
            use rayon::prelude::*;
            rays.par_iter().map(|r| accel.intersect(r)).collect()
        })
    };
    let (ha, hb) = (answers(a), answers(b));
    let mut r = Report::default();
    for (x, y) in ha.iter().zip(&hb) {
        match (x, y) {
            (None, None) => {}
            (Some(x), Some(y)) => {
                r.hits += 1;
                let rel = (x.t - y.t).abs() / x.t.abs().max(y.t.abs()).max(f32::MIN_POSITIVE);
                r.max_rel_t = r.max_rel_t.max(rel);
                let same_prim = (x.geom_id, x.prim_id) == (y.geom_id, y.prim_id);
                match (same_prim, rel <= T_REL_TOL) {
                    (true, true) => {}
                    (true, false) => r.t += 1,
                    (false, true) => r.ties += 1,
                    (false, false) => r.prim += 1,
                }
            }
            _ => r.hit_miss += 1,
        }
    }
    r
}

fn occlusion_disagreements(a: &dyn Accel, b: &dyn Accel, rays: &[Ray]) -> usize {
    util::on_render_threads(|| {
        use rayon::prelude::*;
        rays.par_iter().filter(|r| a.occluded(r) != b.occluded(r)).count()
    })
}

fn random_in(bounds: &Aabb, rng: &mut SplitMix64) -> Vec3 {
    bounds.min + bounds.extent() * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32())
}

/// From a sphere around the scene toward random points inside its bounds.
fn rays_from_outside(bounds: &Aabb, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    let radius = bounds.extent().length();
    (0..n)
        .map(|_| {
            let o = bounds.center() + radius * rng.unit_vector();
            let target = random_in(bounds, &mut rng);
            Ray::new(o, (target - o).normalize())
        })
        .collect()
}

/// From random points inside the bounds (many inside the mesh) in random directions.
fn rays_from_inside(bounds: &Aabb, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    (0..n).map(|_| Ray::new(random_in(bounds, &mut rng), rng.unit_vector())).collect()
}

/// Nearly tangent to a random triangle: the ray passes over its centroid at an angle
/// of 10⁻³ rad to its plane.
fn rays_grazing(mesh: &TriangleMesh, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    let scale = mesh.bounds().extent().length();
    let mut rays = Vec::with_capacity(n);
    while rays.len() < n {
        let i = (rng.next_u64() % mesh.len() as u64) as usize;
        if !mesh.is_valid_triangle(i) {
            continue;
        }
        let [p0, p1, p2] = mesh.triangle(i).unwrap();
        let normal = (p1 - p0).cross(p2 - p0).normalize();
        let tangent = rng.unit_vector().reject_from(normal).normalize_or_zero();
        if tangent == Vec3::ZERO {
            continue;
        }
        let d = (tangent + 1e-3 * normal).normalize();
        let centroid = (p0 + p1 + p2) / 3.0;
        rays.push(Ray::new(centroid - 0.05 * scale * d, d));
    }
    rays
}

/// Shadow-ray segments between random points in the bounds.
fn segments(bounds: &Aabb, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    (0..n)
        .map(|_| {
            let a = random_in(bounds, &mut rng);
            let b = random_in(bounds, &mut rng);
            Ray::with_range(a, b - a, 0.0, 1.0)
        })
        .collect()
}

fn check(name: &str, shapes: &[Shape], grazing_from: Option<&TriangleMesh>) {
    let backends = util::backends(shapes, true);
    let [embree, bvh] = &backends[..] else {
        eprintln!("NOTICE: {name}: agreement needs both backends; this build has only the BVH");
        return;
    };
    let bounds = shapes.iter().fold(Aabb::EMPTY, |b, s| match s {
        Shape::Triangles(m) => b.union(m.bounds()),
        Shape::Spheres(s) => s.iter().fold(b, |b, s| b.union(s.bounds())),
    });
    let primary = workload::primary_rays(&bounds, 256, 256);
    let points = workload::surface_points(bvh.as_ref(), &primary);
    let mut kinds = vec![
        ("outside", rays_from_outside(&bounds, 100_000, 1)),
        ("inside", rays_from_inside(&bounds, 100_000, 2)),
        ("camera", primary.clone()),
        ("surface", workload::incoherent_rays(&points, 3)),
    ];
    if let Some(mesh) = grazing_from {
        kinds.push(("grazing", rays_grazing(mesh, 100_000, 4)));
    }
    for (kind, rays) in &kinds {
        let r = compare(embree.as_ref(), bvh.as_ref(), rays);
        eprintln!("{name} {kind}: {r:?}");
        assert!(r.hits > rays.len() / 20, "{name} {kind}: too few hits to test anything: {r:?}");
        let allowed = if *kind == "grazing" { rays.len() / 10_000 } else { 0 };
        assert!(r.hit_miss <= allowed, "{name} {kind}: hit/miss disagreements: {r:?}");
        assert!(r.prim <= allowed, "{name} {kind}: different primitive at a different t: {r:?}");
        assert!(r.t <= allowed, "{name} {kind}: same primitive, t beyond {T_REL_TOL}: {r:?}");
        assert!(r.ties <= rays.len() / 1000, "{name} {kind}: too many ties: {r:?}");
    }
    let segs = segments(&bounds, 100_000, 5);
    let disagree = occlusion_disagreements(embree.as_ref(), bvh.as_ref(), &segs);
    let shadows = workload::shadow_rays(&bounds, &points);
    let disagree_shadow = occlusion_disagreements(embree.as_ref(), bvh.as_ref(), &shadows);
    eprintln!(
        "{name} occlusion: {disagree} of {} segments, {disagree_shadow} of {} shadow rays",
        segs.len(),
        shadows.len()
    );
    assert_eq!(disagree, 0, "{name}: occlusion disagreements on random segments");
    assert_eq!(disagree_shadow, 0, "{name}: occlusion disagreements on shadow rays");
}

#[test]
fn dragon() {
    let Some(mesh) = util::dragon("agreement::dragon") else { return };
    check("dragon", &[Shape::Triangles(mesh.clone())], Some(&mesh));
}

#[test]
fn icosphere_and_soup() {
    let sphere = generate::icosphere(Vec3::new(0.5, 0.5, 0.5), 0.4, 6);
    let soup = generate::triangle_soup(200_000, 0.01, 11);
    let shapes = vec![Shape::Triangles(Arc::new(sphere.clone())), Shape::Triangles(Arc::new(soup))];
    check("icosphere+soup", &shapes, Some(&sphere));
}

#[test]
fn analytic_spheres() {
    let mut rng = SplitMix64(21);
    let spheres: Vec<Sphere> = (0..2000)
        .map(|_| Sphere {
            center: Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0,
            radius: 0.05 + 0.3 * rng.next_f32(),
        })
        .collect();
    let floor = TriangleMesh::new(
        vec![
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(11.0, 0.0, -1.0),
            Vec3::new(11.0, 0.0, 11.0),
            Vec3::new(-1.0, 0.0, 11.0),
        ],
        vec![[0, 2, 1], [0, 3, 2]],
    );
    check("spheres", &[Shape::Spheres(Arc::new(spheres)), Shape::Triangles(Arc::new(floor))], None);
}
