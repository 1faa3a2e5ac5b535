//! Embree and our BVH must answer the same: for seeded rays of several kinds, on the
//! 871k-triangle dragon and on generated meshes, both report the same hit or miss,
//! the same primitive, and the same t to a tight relative tolerance.
//!
//! Where two triangles share the hit point (an edge or vertex), either is a correct
//! closest hit, so a different primitive at the same t (within the tolerance) counts
//! as a tie, not as a disagreement. So does any other disagreement that the exact
//! (f64) reference finds both answers consistent with: a hit within rounding of an
//! open edge that one backend takes and the other passes by (Embree's SSE, AVX, AVX2
//! and AVX-512 kernels each round such cases their own way).

use std::sync::Arc;

use glam::Vec3;
use snell::accel::{Accel, BuildQuality, Hit, workload};
use snell::geom::shape::generate;
use snell::geom::{Aabb, Ray, SplitMix64};
use snell::geom::{Shape, Sphere, TriangleMesh};

use crate::util;

/// Relative tolerance on t: about 840 ulps of t (2⁻²³ ≈ 1.2·10⁻⁷ per ulp). Embree
/// (Plücker test in robust mode, Möller-style otherwise, each ISA rounding its own
/// way) and our watertight test (Woop et al. 2013) round differently; both are within
/// a few ulps of the exact t for well-conditioned hits, so this bound holds with
/// room on every ISA.
const T_REL_TOL: f32 = 1e-4;

/// How far apart two correct float answers for t may be: [`T_REL_TOL`] relative, plus
/// the absolute rounding of the coordinates involved, 64 ulps of their magnitude,
/// along the ray: a ray starting 10⁻³ from a surface gets t with an error of a few
/// ulps of the coordinates' magnitude, not of t, and a ray at angle θ to the surface
/// (|cos| = |d̂·n| between the ray and the normal `ng`) turns a position error δ
/// into a t error δ/|cos|, which grows without bound for grazing rays.
fn t_tolerance(ray: &Ray, t: f32, ng: Vec3) -> f32 {
    let magnitude = ray.o.abs().max_element() + ray.at(t).abs().max_element();
    let cos = (ray.d.normalize_or_zero().dot(ng)).abs().max(1e-6);
    T_REL_TOL * t.abs() + 64.0 * f32::EPSILON * magnitude / (ray.d.length() * cos)
}

#[derive(Debug, Default)]
struct Report {
    hits: usize,
    hit_miss: usize,
    prim: usize,
    ties: usize,
    /// Disagreements the exact reference finds both answers consistent with.
    edge_ties: usize,
    t: usize,
    max_rel_t: f32,
    /// Disagreements where the f64 reference says Embree's answer is wrong.
    embree_wrong: usize,
    /// Disagreements where the f64 reference says our BVH's answer is wrong.
    bvh_wrong: usize,
}

/// The kind of a disagreement: which count of [`Report`] it goes into.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Disagreement {
    HitMiss,
    Prim,
    Tie,
    T,
}

impl Report {
    fn count(&mut self, kind: Disagreement) -> &mut usize {
        match kind {
            Disagreement::HitMiss => &mut self.hit_miss,
            Disagreement::Prim => &mut self.prim,
            Disagreement::Tie => &mut self.ties,
            Disagreement::T => &mut self.t,
        }
    }
}

fn compare(shapes: &[Shape], a: &dyn Accel, b: &dyn Accel, rays: &[Ray]) -> Report {
    let answers = |accel: &dyn Accel| -> Vec<Option<Hit>> {
        util::on_render_threads(|| {
            use rayon::prelude::*;
            rays.par_iter().map(|r| accel.intersect(r)).collect()
        })
    };
    let (ha, hb) = (answers(a), answers(b));
    let mut r = Report::default();
    let mut disputed: Vec<(usize, Disagreement)> = Vec::new();
    for (i, (x, y)) in ha.iter().zip(&hb).enumerate() {
        match (x, y) {
            (None, None) => {}
            (Some(x), Some(y)) => {
                r.hits += 1;
                let rel = (x.t - y.t).abs() / x.t.abs().max(y.t.abs()).max(f32::MIN_POSITIVE);
                r.max_rel_t = r.max_rel_t.max(rel);
                let same_prim = (x.geom_id, x.prim_id) == (y.geom_id, y.prim_id);
                let tol = t_tolerance(&rays[i], x.t.max(y.t), x.ng).max(t_tolerance(&rays[i], x.t.max(y.t), y.ng));
                let close = (x.t - y.t).abs() <= tol;
                let kind = match (same_prim, close) {
                    (true, true) => continue,
                    (true, false) => Disagreement::T,
                    (false, true) => Disagreement::Tie,
                    (false, false) => Disagreement::Prim,
                };
                *r.count(kind) += 1;
                disputed.push((i, kind));
            }
            _ => {
                r.hit_miss += 1;
                disputed.push((i, Disagreement::HitMiss));
            }
        }
    }
    // Settle each disagreement against the exact (f64, brute-force) answer.
    let settled: Vec<(bool, bool)> = util::on_render_threads(|| {
        use rayon::prelude::*;
        disputed
            .par_iter()
            .map(|&(i, _)| {
                let reference = reference::closest(shapes, &rays[i]);
                let ray = &rays[i];
                (!reference::consistent(ray, &reference, &ha[i]), !reference::consistent(ray, &reference, &hb[i]))
            })
            .collect()
    });
    r.embree_wrong = settled.iter().filter(|s| s.0).count();
    r.bvh_wrong = settled.iter().filter(|s| s.1).count();
    // Where both answers are consistent with the exact one, either is right: a tie.
    for (&(_, kind), _) in disputed.iter().zip(&settled).filter(|(_, s)| !s.0 && !s.1) {
        if kind != Disagreement::Tie {
            *r.count(kind) -= 1;
            r.edge_ties += 1;
        }
    }
    r
}

/// Segments on which the backends disagree, as (total, Embree wrong, BVH wrong) by
/// the f64 reference.
fn occlusion_disagreements(shapes: &[Shape], a: &dyn Accel, b: &dyn Accel, rays: &[Ray]) -> (usize, usize, usize) {
    util::on_render_threads(|| {
        use rayon::prelude::*;
        let disputed: Vec<(&Ray, bool, bool)> = rays
            .par_iter()
            .filter_map(|r| {
                let (x, y) = (a.occluded(r), b.occluded(r));
                (x != y).then_some((r, x, y))
            })
            .collect();
        let wrong: Vec<(bool, bool)> = disputed
            .par_iter()
            .map(|&(r, x, y)| match reference::occluded(shapes, r) {
                Some(truth) => (x != truth, y != truth),
                None => (false, false), // a hit within rounding of the segment's end
            })
            .collect();
        (disputed.len(), wrong.iter().filter(|w| w.0).count(), wrong.iter().filter(|w| w.1).count())
    })
}

/// Exact answers, for settling disagreements: every primitive tested in f64.
mod reference {
    use snell::geom::Ray;
    use snell::geom::Shape;
    use snell::geom::{Hit, shadow_t_max};

    /// A primitive the ray passes through or within rounding of.
    pub struct RefHit {
        pub t: f64,
        pub ids: (u32, u32),
        /// Smallest barycentric (negative outside the triangle); for spheres, the
        /// relative depth of the ray inside the silhouette.
        pub edge: f64,
        /// How close to an edge float rounding can move the hit: about 32 ulps of the
        /// coordinates' magnitude over the triangle's smallest altitude.
        pub edge_tol: f64,
    }

    impl RefHit {
        /// A clear hit: inside, beyond the reach of rounding.
        pub fn clear(&self) -> bool {
            self.edge >= self.edge_tol
        }
    }

    /// Every primitive the ray hits, or nearly hits, within its range.
    fn hits(shapes: &[Shape], ray: &Ray) -> Vec<RefHit> {
        let o = ray.o.as_dvec3();
        let d = ray.d.as_dvec3();
        let ulp = f64::from(f32::EPSILON);
        let mut out = Vec::new();
        for (g, shape) in shapes.iter().enumerate() {
            match shape {
                Shape::Triangles(m) => {
                    for i in 0..m.len() {
                        if !m.is_valid_triangle(i) {
                            continue;
                        }
                        let [p0, p1, p2] = m.triangle(i).unwrap().map(|p| p.as_dvec3());
                        let (e1, e2) = (p1 - p0, p2 - p0);
                        let pv = d.cross(e2);
                        let det = e1.dot(pv);
                        if det == 0.0 {
                            continue;
                        }
                        let tv = o - p0;
                        let u = tv.dot(pv) / det;
                        let qv = tv.cross(e1);
                        let v = d.dot(qv) / det;
                        let t = e2.dot(qv) / det;
                        let edge = u.min(v).min(1.0 - u - v);
                        let longest = e1.length().max(e2.length()).max((p2 - p1).length());
                        let altitude = e1.cross(e2).length() / longest;
                        let magnitude = o.abs().max_element() + (o + t * d).abs().max_element();
                        let edge_tol = 32.0 * ulp * magnitude / altitude;
                        if edge > -edge_tol {
                            out.push(RefHit { t, ids: (g as u32, i as u32), edge, edge_tol });
                        }
                    }
                }
                Shape::Spheres(s) => {
                    for (i, sp) in s.iter().enumerate() {
                        let c = sp.center.as_dvec3();
                        let r = f64::from(sp.radius);
                        let a = d.dot(d);
                        let f = o - c;
                        let b = f.dot(d);
                        // Distance² from the center to the line, computed stably.
                        let l = f - (b / a) * d;
                        let disc = r * r - l.dot(l);
                        if disc < 0.0 {
                            continue;
                        }
                        let q = (a * disc).sqrt();
                        let edge = disc / (r * r);
                        for t in [(-b - q) / a, (-b + q) / a] {
                            out.push(RefHit { t, ids: (g as u32, i as u32), edge, edge_tol: 1e-5 });
                        }
                    }
                }
            }
        }
        let (t0, t1) = (f64::from(ray.t_min), f64::from(ray.t_max));
        out.retain(|h| h.t >= t0 && h.t <= t1);
        out.sort_by(|a, b| a.t.total_cmp(&b.t));
        out
    }

    /// The primitives along the ray, nearest first.
    pub fn closest(shapes: &[Shape], ray: &Ray) -> Vec<RefHit> {
        hits(shapes, ray)
    }

    /// Whether a backend's answer is one a correct float implementation may give: a
    /// miss only where every exact hit is within rounding of an edge; a hit only on a
    /// primitive the ray passes through (or within rounding of), at its t, with no
    /// clear hit in front of it.
    pub fn consistent(ray: &Ray, reference: &[RefHit], answer: &Option<Hit>) -> bool {
        match answer {
            None => reference.iter().all(|h| !h.clear()),
            Some(hit) => {
                let t = f64::from(hit.t);
                let tol = f64::from(super::t_tolerance(ray, hit.t, hit.ng));
                let candidate = reference.iter().any(|h| h.ids == (hit.geom_id, hit.prim_id) && (h.t - t).abs() <= tol);
                let skipped = reference.iter().any(|h| h.clear() && h.t < t - tol);
                candidate && !skipped
            }
        }
    }

    /// Whether the segment is blocked, or `None` when a hit lies within rounding of
    /// its end or of an edge (either answer is right).
    pub fn occluded(shapes: &[Shape], ray: &Ray) -> Option<bool> {
        let end = f64::from(shadow_t_max(ray.t_max));
        let wide = Ray { t_max: ray.t_max * 1.001 + 1e-6, ..*ray };
        let all = hits(shapes, &wide);
        let ambiguous =
            all.iter().any(|h| (h.t - end).abs() < 1e-5 * end.max(1.0) || !h.clear() && h.edge > -h.edge_tol);
        if ambiguous {
            return None;
        }
        Some(all.iter().any(|h| h.clear() && h.t <= end))
    }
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
    check_at(name, shapes, grazing_from, BuildQuality::default());
}

/// [`check`] with both backends built at `quality`.
fn check_at(name: &str, shapes: &[Shape], grazing_from: Option<&TriangleMesh>, quality: BuildQuality) {
    let backends = util::backends_at(shapes, true, quality);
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
        let r = compare(shapes, embree.as_ref(), bvh.as_ref(), rays);
        eprintln!("{name} {kind}: {r:?}");
        assert!(r.hits > rays.len() / 20, "{name} {kind}: too few hits to test anything: {r:?}");
        // Well-conditioned rays: no disagreement beyond edge ties. Rays at 10⁻³ rad to
        // a scanned surface are ill-conditioned (t errors grow as 1/sin θ), so there up
        // to 1 in 2,000 may differ; every difference is settled by the exact reference.
        let allowed = if *kind == "grazing" { rays.len() / 2_000 } else { 0 };
        assert!(r.hit_miss <= allowed, "{name} {kind}: hit/miss disagreements: {r:?}");
        assert!(r.prim <= allowed, "{name} {kind}: different primitive at a different t: {r:?}");
        assert!(r.t <= allowed, "{name} {kind}: same primitive, t beyond tolerance: {r:?}");
        assert!(r.ties + r.edge_ties <= rays.len() / 1000, "{name} {kind}: too many ties: {r:?}");
        assert_eq!(r.bvh_wrong, 0, "{name} {kind}: the exact reference contradicts our BVH: {r:?}");
    }
    for (what, rays) in
        [("segments", segments(&bounds, 100_000, 5)), ("shadow", workload::shadow_rays(&bounds, &points))]
    {
        let (disagree, embree_wrong, bvh_wrong) = occlusion_disagreements(shapes, embree.as_ref(), bvh.as_ref(), &rays);
        eprintln!(
            "{name} occlusion {what}: {disagree} of {} disagree (Embree wrong {embree_wrong}, BVH wrong {bvh_wrong})",
            rays.len()
        );
        assert!(disagree <= rays.len() / 20_000, "{name} {what}: occlusion disagreements: {disagree}");
        assert_eq!(bvh_wrong, 0, "{name} {what}: the exact reference contradicts our BVH's occlusion answer");
    }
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
fn spatial_splits_at_high_quality() {
    // Embree's high quality and our BVH's spatial splits (SBVH), on a closed mesh and
    // a soup whose overlapping triangles the spatial splits cut through.
    let sphere = generate::icosphere(Vec3::new(0.5, 0.5, 0.5), 0.4, 5);
    let soup = generate::triangle_soup(50_000, 0.05, 12);
    let shapes = vec![Shape::Triangles(Arc::new(sphere.clone())), Shape::Triangles(Arc::new(soup))];
    check_at("icosphere+soup, high quality", &shapes, Some(&sphere), BuildQuality::High);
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
