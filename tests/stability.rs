//! Numerical stability at the extremes: scene scale and distance from the origin
//! (acne and light leaks, robust offset against a fixed ε), re-intersection of rays
//! spawned on extreme triangles through every backend, Fresnel and refraction at their
//! limits, and degenerate input files through load and render.
//!
//! Each test can fail: the scale sweep counts misclassified pixels against an analytic
//! f64 classification of the same camera rays, and asserts zero for the robust offset
//! and non-zero for the lecture's ε at the ends where ε is known to break, so the trade
//! is documented by the suite itself.

use std::sync::Arc;

use glam::{DVec3, Vec3};
use snell::accel::{self, AccelOptions, Backend};
use snell::color::Rgb;
use snell::film::Film;
use snell::geom::{Ray, SplitMix64};
use snell::geom::{Shape, Sphere, TriangleMesh};
use snell::integrator::camera::CameraRays;
use snell::integrator::{self, RenderOptions};
use snell::scene::settings::AcneMethod;
use snell::scene::{Camera, Scene, Surface};
use snell::shading::fresnel::{fresnel_dielectric, fresnel_schlick, fresnel_transmittance};
use snell::shading::light::{Illuminant, Light};
use snell::shading::material::Phong;
use snell::shading::material::{Material, Model};
use snell::shading::refraction::{reflect, refract, sin2_theta_t};

use crate::util;

// ---------------------------------------------------------------- scene-scale sweep

const W: u32 = 48;
const H: u32 = 36;

/// The unit scene: a sphere of radius 1 resting on the plane y = 0 at the origin, lit
/// from the upper left so that its shadow falls to the right, where the camera sees it.
const LIGHT: DVec3 = DVec3::new(-3.0, 4.0, 1.0);
const EYE: DVec3 = DVec3::new(0.0, 3.0, 6.0);
const TARGET: DVec3 = DVec3::new(0.7, 0.5, 0.0);

fn to_f32(v: DVec3) -> Vec3 {
    v.as_vec3()
}

fn lambert() -> Material {
    Material { model: Model::Phong(Phong { diffuse: Rgb::splat(0.5), ..Phong::default() }), ..Material::default() }
}

/// The unit scene scaled by `s` and moved by `t`, rendered with `acne`. The light's
/// intensity grows as s² so that radiance does not depend on the scale.
fn sphere_on_plane(s: f64, t: DVec3, acne: AcneMethod) -> Scene {
    let at = |p: DVec3| to_f32(t + s * p);
    let h = 20.0;
    let plane = TriangleMesh::new(
        vec![
            at(DVec3::new(-h, 0.0, -h)),
            at(DVec3::new(-h, 0.0, h)),
            at(DVec3::new(h, 0.0, h)),
            at(DVec3::new(h, 0.0, -h)),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    let sphere = Sphere { center: at(DVec3::Y), radius: s as f32 };
    let mut scene = Scene {
        shapes: vec![Shape::Triangles(Arc::new(plane)), Shape::Spheres(Arc::new(vec![sphere]))],
        surfaces: vec![Surface { material: 0, ..Surface::default() }, Surface { material: 0, ..Surface::default() }],
        materials: vec![lambert()],
        lights: vec![Light::Point {
            position: at(LIGHT),
            intensity: Rgb::splat((40.0 * s * s) as f32),
            range: None,
            illuminant: Illuminant::D65,
        }],
        camera: Some(Camera::look_at(at(EYE), at(TARGET), Vec3::Y, 50.0)),
        ..Scene::default()
    };
    let st = &mut scene.settings;
    (st.width, st.height, st.spp, st.max_depth, st.threads, st.acne) = (W, H, 1, 2, 2, acne);
    scene
}

/// What an f64 ray through the unit scene sees (the camera ray's f32 origin and
/// direction, mapped back to the unit scene).
#[derive(Clone, Copy, PartialEq)]
enum Seen {
    /// The plane, lit (with a margin around the shadow's edge), and its radiance.
    LitPlane(f64),
    /// The plane, surely in the sphere's shadow.
    ShadowedPlane,
    /// The sphere, facing the light by cos > 0.3, and its radiance.
    LitSphere(f64),
    /// Anything else: near an edge, the sphere's dark side, the background.
    Unsure,
}

/// Entry and exit of the line o + t·d (unit d) through the unit scene's sphere.
fn unit_sphere_hits(o: DVec3, d: DVec3) -> Option<(f64, f64, f64)> {
    let oc = o - DVec3::Y;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - 1.0);
    // The line's distance from the center (in radii).
    let dist = (oc - b * d).length();
    (disc >= 0.0).then(|| (-b - disc.sqrt(), -b + disc.sqrt(), dist))
}

fn classify(o: DVec3, d: DVec3) -> Seen {
    let lambert = |p: DVec3, n: DVec3| {
        let l = LIGHT - p;
        let cos = n.dot(l.normalize());
        (0.5 / std::f64::consts::PI * 40.0 * cos / l.length_squared(), cos)
    };
    let sphere = unit_sphere_hits(o, d);
    let t_plane = if d.y < 0.0 { -o.y / d.y } else { f64::INFINITY };
    match sphere {
        Some((t0, _, dist)) if t0 > 0.0 && t0 < t_plane => {
            let p = o + t0 * d;
            let (radiance, cos) = lambert(p, p - DVec3::Y);
            if dist < 0.95 && cos > 0.3 { Seen::LitSphere(radiance) } else { Seen::Unsure }
        }
        Some((_, _, dist)) if dist > 0.95 => Seen::Unsure,
        _ if t_plane.is_finite() => {
            let p = o + t_plane * d;
            if p.x.abs() > 19.0 || p.z.abs() > 19.0 {
                return Seen::Unsure;
            }
            let to_light = LIGHT - p;
            let (dist_to_light, dir) = (to_light.length(), to_light.normalize());
            match unit_sphere_hits(p, dir) {
                Some((t0, t1, dist)) if t1 > 0.0 && t0 < dist_to_light => {
                    if dist < 0.97 {
                        Seen::ShadowedPlane
                    } else {
                        Seen::Unsure
                    }
                }
                Some((_, _, dist)) if dist < 1.03 => Seen::Unsure,
                _ => Seen::LitPlane(lambert(p, DVec3::Y).0),
            }
        }
        _ => Seen::Unsure,
    }
}

/// Per pixel: what all of a 3×3 grid of camera rays over the pixel see, if they agree.
fn pixel_truth(camera: &CameraRays, s: f64, t: DVec3, x: u32, y: u32) -> Seen {
    let mut seen = None;
    for j in 0..3 {
        for i in 0..3 {
            let r = camera.ray(x as f32 + 0.05 + 0.45 * i as f32, y as f32 + 0.05 + 0.45 * j as f32);
            let o = (r.o.as_dvec3() - t) / s;
            let here = classify(o, r.d.as_dvec3().normalize());
            match (seen, here) {
                (_, Seen::Unsure) => return Seen::Unsure,
                (None, h) => seen = Some(h),
                (Some(Seen::LitPlane(_)), Seen::LitPlane(_))
                | (Some(Seen::LitSphere(_)), Seen::LitSphere(_))
                | (Some(Seen::ShadowedPlane), Seen::ShadowedPlane) => {}
                _ => return Seen::Unsure,
            }
        }
    }
    // Agreed; with the radiance at the pixel's center (the grid's middle ray).
    let r = camera.ray(x as f32 + 0.5, y as f32 + 0.5);
    classify((r.o.as_dvec3() - t) / s, r.d.as_dvec3().normalize())
}

/// Pixel counts of one render.
#[derive(Debug, Default, Clone, Copy)]
struct Counts {
    /// Pixels surely lit (plane or sphere) that the render shows dark: acne.
    acne: usize,
    /// Plane pixels surely in the shadow that the render shows lit: leaks.
    leaks: usize,
    /// Pixels surely lit, and surely shadowed: how many the counts are out of.
    lit: usize,
    shadowed: usize,
}

fn count(film: &Film, scene: &Scene, s: f64, t: DVec3) -> Counts {
    let camera = CameraRays::new(scene.camera.as_ref().unwrap(), W, H).unwrap();
    let mut c = Counts::default();
    for y in 0..H {
        for x in 0..W {
            let l = f64::from(film.pixel(x, y).x);
            assert!(film.pixel(x, y).is_finite(), "pixel ({x}, {y}) is {:?}", film.pixel(x, y));
            match pixel_truth(&camera, s, t, x, y) {
                Seen::LitPlane(want) | Seen::LitSphere(want) => {
                    c.lit += 1;
                    c.acne += usize::from(l < 0.5 * want);
                }
                Seen::ShadowedPlane => {
                    c.shadowed += 1;
                    c.leaks += usize::from(l > 1e-3);
                }
                Seen::Unsure => {}
            }
        }
    }
    c
}

/// (scale, translation) pairs: scales 10⁻⁴…10⁶ at the origin, and moved up to 10⁶ away
/// while the scene stays at least 10⁻³ of its distance (below that a sphere is only a
/// few ulps thick and no offset can help: see `src/geom/offset.rs`).
const PLACES: [(f64, f64); 14] = [
    (1e-4, 0.0),
    (1e-3, 0.0),
    (1e-2, 0.0),
    (1.0, 0.0),
    (1e2, 0.0),
    (1e4, 0.0),
    (1e6, 0.0),
    (1e-1, 1e2),
    (1.0, 1e3),
    (1.0, 1e4),
    (1e-1, 1e4),
    (1e2, 1e5),
    (1e3, 1e6),
    (1e4, 1e6),
];

fn sweep(acne: AcneMethod, backend: Backend, places: &[(f64, f64)]) -> Vec<(f64, f64, Counts)> {
    places
        .iter()
        .map(|&(s, d)| {
            let t = d * DVec3::new(0.6, -0.48, 0.64);
            let scene = sphere_on_plane(s, t, acne);
            let options = AccelOptions { backend, ..integrator::accel_options(&scene.settings) };
            let accel = accel::build(&scene.shapes, &options).unwrap_or_else(|e| panic!("{backend}: {e}"));
            let render = integrator::render_with(&scene, accel.as_ref(), &RenderOptions::default()).unwrap();
            let c = count(&render.film, &scene, s, t);
            eprintln!("{backend} {acne:?}: scale {s:e}, distance {d:e}: {c:?}");
            (s, d, c)
        })
        .collect()
}

fn assert_clean(backend: Backend, results: &[(f64, f64, Counts)]) {
    for &(s, d, c) in results {
        assert!(c.lit > 300 && c.shadowed > 30, "{backend}: scale {s:e}, distance {d:e}: too few sure pixels {c:?}");
        assert_eq!((c.acne, c.leaks), (0, 0), "{backend}: robust offset at scale {s:e}, distance {d:e}: {c:?}");
    }
}

/// Scales 10⁻³…10⁶, up to 10⁶ from the origin: no acne, no leak, on every backend
/// (10⁻⁴ has its own test below).
#[test]
fn robust_offset_has_no_acne_and_no_leaks_at_any_scale() {
    for &backend in Backend::available() {
        let results = sweep(AcneMethod::Robust, backend, &PLACES[1..]);
        assert_clean(backend, &results);
    }
}

/// Found by this suite: at scale 10⁻⁴ (the whole scene within 1/32 of the origin)
/// Wächter & Binder's fixed near-origin offset of 1/65536 is 15% of the sphere's
/// radius, and moved the shadow's edge (1 lit pixel dark, 2 shadowed pixels lit, of
/// 1165 and 120). `robust_origin` now scales that offset with the scene below 1/32.
#[test]
fn robust_offset_at_scale_1e_minus_4() {
    for &backend in Backend::available() {
        assert_clean(backend, &sweep(AcneMethod::Robust, backend, &PLACES[..1]));
    }
}

/// The lecture's fixed ε has units. ε = 10⁻³: as large as a 10⁻⁴ scene, it loses the
/// whole shadow (every shadowed pixel lit), and below the hit points' rounding error
/// at scale ≥ 10⁴ or 10⁵ from the origin it gives acne. ε = 10⁻⁵ already gives acne
/// on a unit scene 10³ from the origin. Both are clean at unit scale at the origin.
#[test]
fn fixed_epsilon_fails_at_both_ends() {
    let backend = Backend::default_for_build();
    let find = |r: &[(f64, f64, Counts)], s: f64, d: f64| r.iter().find(|r| r.0 == s && r.1 == d).unwrap().2;
    let big = sweep(AcneMethod::Epsilon(1e-3), backend, &PLACES);
    let unit = find(&big, 1.0, 0.0);
    assert_eq!((unit.acne, unit.leaks), (0, 0), "ε works at unit scale: {unit:?}");
    for (s, d) in [(1e4, 0.0), (1e6, 0.0), (1e2, 1e5), (1e3, 1e6), (1e4, 1e6)] {
        let c = find(&big, s, d);
        assert!(c.acne >= 3, "ε = 1e-3 at scale {s:e}, distance {d:e}: expected acne, {c:?}");
    }
    let tiny = find(&big, 1e-4, 0.0);
    assert_eq!(tiny.leaks, tiny.shadowed, "ε = 1e-3 at scale 1e-4: expected the whole shadow lost, {tiny:?}");
    let small = sweep(AcneMethod::Epsilon(1e-5), backend, &[(1.0, 0.0), (1.0, 1e3)]);
    assert_eq!((small[0].2.acne, small[0].2.leaks), (0, 0), "ε = 1e-5 at unit scale: {:?}", small[0].2);
    assert!(small[1].2.acne >= 50, "ε = 1e-5, unit scene 1e3 away: expected acne, {:?}", small[1].2);
}

// ---------------------------------------------------------------- re-intersection

/// 10^U(−e, e), pbrt-v4's `pExp`.
fn p_exp(rng: &mut SplitMix64, e: f32) -> f32 {
    10f32.powf(-e + 2.0 * e * rng.next_f32())
}

/// pbrt-v4's `Triangle, Reintersect` through every backend and the integrator's own
/// surface point: a triangle of size ~10^U(−3, 0.5)·s at distance ~s = 10^U(−8, 8)
/// from the origin, hit from a random origin; rays spawned at the hit point
/// (`SurfacePoint` + `spawn_ray`) in 100 random directions never hit it again.
#[test]
fn spawned_rays_never_rehit_their_triangle_on_any_backend() {
    let mut tested = 0;
    for i in 0..600u64 {
        let mut rng = SplitMix64(10_000 + i);
        let scale = p_exp(&mut rng, 8.0);
        let c = scale * (2.0 * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 1.0);
        let size = scale * 10f32.powf(-3.0 + 3.5 * rng.next_f32());
        let v: Vec<Vec3> = (0..3).map(|_| c + size * rng.unit_vector()).collect();
        let mesh = TriangleMesh::new(v.clone(), vec![[0, 1, 2]]);
        if !mesh.is_valid_triangle(0) {
            continue;
        }
        let shapes = vec![Shape::Triangles(Arc::new(mesh))];
        let scene = Scene { shapes: shapes.clone(), surfaces: vec![Surface::default()], ..Scene::default() };
        let (b1, b2) = (0.1 + 0.4 * rng.next_f32(), 0.1 + 0.4 * rng.next_f32());
        let target = (1.0 - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2];
        let o = c + 3.0 * scale * rng.unit_vector();
        let camera = Ray::new(o, target - o);
        let dirs: Vec<Vec3> = (0..100).map(|_| rng.unit_vector()).collect();
        for accel in util::backends(&shapes, true) {
            let Some(hit) = accel.intersect(&camera) else { continue };
            tested += 1;
            let sp = scene.surface_point(&camera, &hit);
            for (j, &d) in dirs.iter().enumerate() {
                let ray = snell::geom::spawn_ray(sp.p, sp.p_error, sp.ng, d, AcneMethod::Robust);
                if let Some(again) = accel.intersect(&ray) {
                    panic!("{}: triangle {i} ray {j} re-hit at t = {:e}: {v:?}", accel.info().backend, again.t);
                }
            }
        }
    }
    assert!(tested > 500 * Backend::available().len(), "only {tested} triangle hits");
}

// ---------------------------------------------------------------- Fresnel extremes

/// η values: 1 exactly, near 1, glass and water both ways, diamond, up to 4, and the
/// glTF limits 0 and ∞; cosθ values from 0 to 1 inclusive, thousands of them.
fn etas() -> Vec<f32> {
    let mut e = vec![1.0, 1.0 + f32::EPSILON, 1.0 - f32::EPSILON / 2.0, 1e-6, 4.0, f32::INFINITY, 0.0];
    for i in 0..=60 {
        let n = 1.0 + 3.0 * i as f32 / 60.0;
        e.extend([n, 1.0 / n]);
    }
    e
}

fn cosines() -> Vec<f32> {
    let mut c: Vec<f32> = (0..=2000).map(|i| i as f32 / 2000.0).collect();
    c.extend([f32::MIN_POSITIVE, 1e-30, 1e-7, 1.0 - f32::EPSILON, 1.0 - f32::EPSILON / 2.0]);
    c
}

#[test]
fn fresnel_is_finite_bounded_and_conserves_energy_everywhere() {
    for eta in etas() {
        for cos in cosines() {
            let (r, t, s) = (fresnel_dielectric(cos, eta), fresnel_transmittance(cos, eta), fresnel_schlick(cos, eta));
            let what = format!("η = {eta:e}, cosθ = {cos:e}: R = {r}, T = {t}, Schlick = {s}");
            assert!(r.is_finite() && t.is_finite() && s.is_finite(), "{what}");
            // T may round one ulp above 1 (η = 1 + ulp, T = 1.0000001).
            assert!((0.0..=1.0).contains(&r) && (0.0..=1.0 + 1e-6).contains(&t) && (0.0..=1.0).contains(&s), "{what}");
            if eta != 0.0 {
                assert!((r + t - 1.0).abs() <= 1e-6, "R + T ≠ 1: {what}");
            }
        }
    }
    // η = 1: nothing reflected; η = ∞ (glTF's "infinite"): everything.
    for cos in cosines() {
        assert_eq!((fresnel_dielectric(cos, 1.0), fresnel_schlick(cos, 1.0)), (0.0, 0.0));
        assert_eq!((fresnel_dielectric(cos, f32::INFINITY), fresnel_schlick(cos, f32::INFINITY)), (1.0, 1.0));
    }
    // η = 0 (a medium of index 0 beyond the surface): total reflection at every angle.
    for cos in cosines() {
        assert_eq!(fresnel_dielectric(cos, 0.0), 1.0, "η = 0, cosθ = {cos}");
    }
    // Normal incidence: ((η − 1)/(η + 1))², up to η = 4 (F = 0.36).
    assert!((fresnel_dielectric(1.0, 4.0) - 0.36).abs() < 1e-6);
}

/// Found by this suite, and documented rather than fixed (it is Schlick's, not a bug):
/// Schlick's F = f + (1 − f)(1 − cosθ)⁵ does not vanish as η → 1; f → 0 but the
/// grazing term stays, so at η = 1 + 1 ulp and cosθ = 0.013 Schlick gives 0.94 where
/// the exact F is 10⁻⁷ (and η = 1 exactly gives 0): a jump of 0.94 in η.
#[test]
fn schlick_jumps_at_index_one() {
    let eta = 1.0 + f32::EPSILON;
    assert!(fresnel_dielectric(0.013, eta) < 1e-6);
    assert!(fresnel_schlick(0.013, eta) > 0.9);
    assert_eq!(fresnel_schlick(0.013, 1.0), 0.0);
}

#[test]
fn refraction_is_unit_length_and_agrees_with_fresnel_on_tir() {
    let mut rng = SplitMix64(77);
    for eta in etas() {
        for cos in cosines() {
            let sin = (1.0 - cos * cos).max(0.0).sqrt();
            let v = Vec3::new(sin, -cos, 0.0);
            let r = reflect(v, Vec3::Y);
            assert!(r.is_finite() && (r.length() - 1.0).abs() < 1e-5, "reflect({v}) = {r}");
            match refract(v, Vec3::Y, eta) {
                Some(t) => {
                    let what = format!("η = {eta:e}, cosθ = {cos:e}: refracted {t}");
                    assert!(t.is_finite() && (t.length() - 1.0).abs() < 1e-5, "{what}");
                    assert!(t.y <= 1e-6, "stays on the far side: {what}");
                }
                None => assert_eq!(fresnel_dielectric(cos, eta), 1.0, "refract says TIR, η = {eta}, cosθ = {cos}"),
            }
        }
        // Random incident directions and normals.
        for _ in 0..200 {
            let n = rng.unit_vector();
            let v = rng.unit_vector();
            let v = if v.dot(n) > 0.0 { -v } else { v };
            if let Some(t) = refract(v, n, eta) {
                assert!(t.is_finite() && (t.length() - 1.0).abs() < 1e-5, "η = {eta}: {t}");
            }
        }
    }
}

#[test]
fn one_ulp_around_the_critical_angle() {
    for n in [1.33f32, 1.5, 2.42, 4.0] {
        let eta = 1.0 / n;
        // The last cosθ that refracts, in f32.
        let mut cos = (1.0 - eta * eta).sqrt();
        while sin2_theta_t(cos, eta) > 1.0 {
            cos = snell::geom::float::next_float_up(cos);
        }
        while sin2_theta_t(snell::geom::float::next_float_down(cos), eta) <= 1.0 {
            cos = snell::geom::float::next_float_down(cos);
        }
        let below = snell::geom::float::next_float_down(cos);
        let above = snell::geom::float::next_float_up(cos);
        let dir = |c: f32| Vec3::new((1.0 - c * c).sqrt(), -c, 0.0);
        assert!(refract(dir(below), Vec3::Y, eta).is_none(), "n = {n}: 1 ulp past the critical angle is TIR");
        assert_eq!(fresnel_dielectric(below, eta), 1.0);
        assert_eq!(fresnel_schlick(below, eta), 1.0);
        for c in [cos, above] {
            let t = refract(dir(c), Vec3::Y, eta).expect("refracts at and inside the critical angle");
            assert!((t.length() - 1.0).abs() < 1e-5 && t.is_finite(), "n = {n}: {t}");
            let (r, tr) = (fresnel_dielectric(c, eta), fresnel_transmittance(c, eta));
            assert!(r.is_finite() && tr.is_finite() && (r + tr - 1.0).abs() <= 1e-6, "n = {n}: R = {r}, T = {tr}");
        }
    }
}

// ---------------------------------------------------------------- degenerate inputs

/// Renders `obj` (written into a temporary folder) through a scene file that adds a
/// Lambertian floor below it, a point light and the camera `camera` (TOML), 32×24 at
/// 4 spp on both backends; every pixel must be finite. Returns the films.
fn render_obj(obj: &str, camera: &str) -> Vec<Film> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("model.obj"), obj).unwrap();
    let toml = format!(
        "{camera}\n[render]\nwidth = 32\nheight = 24\nspp = 4\nmax_depth = 4\nthreads = 2\n\
         [material.grey]\ntype = \"phong\"\ndiffuse = 0.5\n\
         [[object]]\ntype = \"mesh\"\nfile = \"model.obj\"\nmaterial = \"grey\"\n\
         [[object]]\ntype = \"plane\"\npoint = [0, -1, 0]\nnormal = [0, 1, 0]\nsize = 20\nmaterial = \"grey\"\n\
         [[light]]\ntype = \"point\"\nposition = [2, 5, 4]\nintensity = 30\n"
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, toml).unwrap();
    let scene = crate::util::load(&path).unwrap_or_else(|e| panic!("{e}"));
    Backend::available()
        .iter()
        .map(|&backend| {
            let options = AccelOptions { backend, ..integrator::accel_options(&scene.settings) };
            let accel = accel::build(&scene.shapes, &options).unwrap_or_else(|e| panic!("{backend}: {e}"));
            let r = integrator::render_with(&scene, accel.as_ref(), &RenderOptions::default()).unwrap();
            if let Some(i) = r.film.pixels().iter().position(|p| !p.is_finite()) {
                panic!("{backend}: pixel {i} is {:?}", r.film.pixels()[i]);
            }
            r.film
        })
        .collect()
}

const CAMERA: &str = "[camera]\neye = [0, 1.5, 4]\ntarget = [0, 0, 0]\nfov = 50";

/// A closed unit cube around the origin, outward winding, as OBJ lines.
const CUBE: &str = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
    f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";

fn same_image(a: &Film, b: &Film, what: &str) {
    let worst = a.pixels().iter().zip(b.pixels()).map(|(p, q)| (*p - *q).abs().max_element()).fold(0.0, f32::max);
    assert!(worst < 1e-4, "{what}: images differ by up to {worst}");
}

#[test]
fn degenerate_triangles_and_duplicate_vertices_render_as_the_clean_mesh() {
    let clean = render_obj(CUBE, CAMERA);
    // Zero-area triangles (a repeated vertex, three collinear vertices) and duplicated
    // vertices that are never hit: the image is the clean cube's.
    let dirty = format!("{CUBE}v 1 1 1\nv 1 1 1\nv 0 0 2\nv 0 0 3\nv 0 0 4\nf 9 10 7\nf 11 12 13\nf 7 7 7\n");
    for (a, b) in clean.iter().zip(&render_obj(&dirty, CAMERA)) {
        same_image(a, b, "cube with zero-area triangles");
    }
    // Every vertex duplicated and faces re-pointed to the copies: the same geometry.
    let mut dup = String::from(CUBE.split("f ").next().unwrap());
    dup.push_str(
        CUBE.split('\n').filter(|l| l.starts_with("v ")).map(|l| format!("{l}\n")).collect::<String>().as_str(),
    );
    for l in CUBE.split('\n').filter(|l| l.starts_with("f ")) {
        let idx: Vec<u32> = l[2..].split(' ').map(|i| i.parse::<u32>().unwrap() + 8).collect();
        dup.push_str(&format!("f {} {} {}\n", idx[0], idx[1], idx[2]));
    }
    for (a, b) in clean.iter().zip(&render_obj(&dup, CAMERA)) {
        same_image(a, b, "cube on duplicated vertices");
    }
}

#[test]
fn coplanar_overlapping_triangles_render_finite_and_lit() {
    // Two quads in the same plane, overlapping by half: z-fighting may pick either,
    // but both are the same material, so every pixel of the overlap is lit the same.
    let obj = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv 0 0 -1\nv 2 0 -1\nv 2 0 1\nv 0 0 1\n\
               f 1 4 3\nf 1 3 2\nf 5 8 7\nf 5 7 6\n";
    let films = render_obj(obj, "[camera]\neye = [0.5, 4, 0.01]\ntarget = [0.5, 0, 0]\nfov = 30");
    for f in &films {
        // The view is all overlap or single quads at y = 0, lit from above: no pixel
        // at the center row is dark (no acne between the coplanar copies).
        for x in 8..24 {
            assert!(f.pixel(x, 12).x > 1e-3, "dark pixel ({x}, 12) on coplanar quads: {:?}", f.pixel(x, 12));
        }
    }
    if let [a, b] = &films[..] {
        same_image(a, b, "coplanar quads, Embree against the BVH");
    }
}

#[test]
fn nan_normals_fall_back_to_flat_shading() {
    // The same cube with NaN vertex normals on every face: the shading normal falls
    // back to the geometric one, so the image equals the flat-shaded cube's.
    let faces: String = CUBE
        .split('\n')
        .filter(|l| l.starts_with("f "))
        .map(|l| l[2..].split(' ').map(|i| format!("{i}//1")).collect::<Vec<_>>().join(" "))
        .map(|f| format!("f {f}\n"))
        .collect();
    let verts: String = CUBE.split('\n').filter(|l| l.starts_with("v ")).map(|l| format!("{l}\n")).collect();
    let nan = format!("{verts}vn nan nan nan\n{faces}");
    for (a, b) in render_obj(CUBE, CAMERA).iter().zip(&render_obj(&nan, CAMERA)) {
        same_image(a, b, "cube with NaN normals");
    }
}

#[test]
fn camera_inside_a_closed_mesh_sees_only_its_inside() {
    // From the cube's center every camera ray hits the cube's inside; the light is
    // outside, so the closed cube shadows everything: the image is black, not NaN.
    for f in render_obj(CUBE, "[camera]\neye = [0.1, 0.2, 0.3]\ntarget = [0, 0, -1]\nfov = 90") {
        let brightest = f.pixels().iter().map(|p| p.max_element()).fold(0.0, f32::max);
        assert_eq!(brightest, 0.0, "light leaked into the closed cube");
    }
}
