//! The Whitted integrator against analytic answers: direct lighting, mirrors, the
//! throughput cutoff; determinism and cancellation; both backends rendering the same
//! image. Glass is in `render_glass.rs`, built with this file's scene helpers. (The
//! image files are tested in `src/film/output.rs`.)
//!
//! Scenes are built in code and rendered small. Every render goes through [`render`],
//! which also asserts that no pixel is NaN or infinite.

use std::f32::consts::PI;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::Vec3;
use snell::accel::{self, AccelOptions, Backend, BuildQuality};
use snell::color::Rgb;
use snell::film::Film;
use snell::geom::shape::generate;
use snell::geom::{Shape, Sphere, TriangleMesh};
use snell::integrator::{self, Render, RenderOptions};
use snell::scene::builtin;
use snell::scene::settings::AcneMethod;
use snell::scene::{Camera, Projection, Scene, Surface};
use snell::shading::ior::Ior;
use snell::shading::light::{Illuminant, Light};
use snell::shading::material::{Dielectric, Phong};
use snell::shading::material::{Material, Mirror, Model};

// ---------------------------------------------------------------- scene building

pub(crate) fn add(scene: &mut Scene, shape: Shape, material: Material) {
    scene.surfaces.push(Surface { material: scene.materials.len() as u32, ..Surface::default() });
    scene.materials.push(material);
    scene.shapes.push(shape);
}

pub(crate) fn mesh(m: TriangleMesh) -> Shape {
    Shape::Triangles(Arc::new(m))
}

pub(crate) fn sphere(center: Vec3, radius: f32) -> Shape {
    Shape::Spheres(Arc::new(vec![Sphere { center, radius }]))
}

/// The quad p0 p1 p2 p3 (counter-clockwise seen from its front).
pub(crate) fn quad(p: [Vec3; 4]) -> TriangleMesh {
    TriangleMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]])
}

/// A square of half-size `h` centred at `c`, facing `n` (one of ±X, ±Y, ±Z).
pub(crate) fn square(c: Vec3, n: Vec3, h: f32) -> TriangleMesh {
    let u = if n.x.abs() > 0.5 { Vec3::Y } else { Vec3::X };
    let v = n.cross(u);
    quad([c - h * u - h * v, c + h * u - h * v, c + h * u + h * v, c - h * u + h * v])
}

/// A closed axis-aligned box with outward winding (12 triangles).
pub(crate) fn cuboid(min: Vec3, max: Vec3) -> TriangleMesh {
    let mut m = TriangleMesh::default();
    for a in 0..3 {
        let (e, u, v) = (Vec3::AXES[a], Vec3::AXES[(a + 1) % 3], Vec3::AXES[(a + 2) % 3]);
        let size = max - min;
        let (du, dv) = (u * size, v * size);
        for (base, front) in [(min + e * size, true), (min, false)] {
            let c = base * e + min * (u + v);
            let corners = if front { [c, c + du, c + du + dv, c + dv] } else { [c, c + dv, c + du + dv, c + du] };
            let k = m.positions.len() as u32;
            m.positions.extend(corners);
            m.indices.extend([[k, k + 1, k + 2], [k, k + 2, k + 3]]);
        }
    }
    m
}

pub(crate) fn lambert(rho: f32) -> Material {
    Material { model: Model::Phong(Phong { diffuse: Rgb::splat(rho), ..Phong::default() }), ..Material::default() }
}

pub(crate) fn emitter(e: Rgb) -> Material {
    Material {
        model: Model::Phong(Phong { diffuse: Rgb::ZERO, ..Phong::default() }),
        emission: e,
        ..Material::default()
    }
}

pub(crate) fn mirror(ks: f32) -> Material {
    Material { model: Model::Mirror(Mirror { reflectance: Rgb::splat(ks) }), ..Material::default() }
}

pub(crate) fn glass(n: f32) -> Dielectric {
    Dielectric { ior: Ior::Constant(n), ..Dielectric::default() }
}

pub(crate) fn dielectric(d: Dielectric) -> Material {
    Material { model: Model::Dielectric(d), ..Material::default() }
}

/// An orthographic camera at `eye` looking along `dir`, `half_width` wide.
pub(crate) fn ortho(eye: Vec3, dir: Vec3, half_width: f32) -> Camera {
    let up = if dir.y.abs() > 0.9 { Vec3::Z } else { Vec3::Y };
    let mut c = Camera::look_at(eye, eye + dir, up, 40.0);
    c.projection = Projection::Orthographic { half_width, half_height: None };
    c
}

/// A scene rendered `size`×`size` at `spp`, camera `camera`.
pub(crate) fn base(camera: Camera, size: u32, spp: u32) -> Scene {
    let mut s = Scene { camera: Some(camera), ..Scene::default() };
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (size, size, spp, 2);
    s
}

// ---------------------------------------------------------------- rendering

/// Asserts that every pixel is finite.
pub(crate) fn assert_finite(film: &Film, what: &str) {
    if let Some(i) = film.pixels().iter().position(|p| !p.is_finite()) {
        panic!("{what}: pixel {i} is {:?}", film.pixels()[i]);
    }
}

/// Renders with the build's default backend (checking for NaN/Inf).
pub(crate) fn render(scene: &Scene) -> Render {
    let r = integrator::render(scene, &RenderOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_finite(&r.film, "render");
    r
}

/// Renders with `backend` (checking for NaN/Inf).
pub(crate) fn render_on(scene: &Scene, backend: Backend) -> Render {
    let options = AccelOptions { backend, ..integrator::accel_options(&scene.settings) };
    let accel = accel::build(&scene.shapes, &options).unwrap_or_else(|e| panic!("{backend}: {e}"));
    let r = integrator::render_with(scene, accel.as_ref(), &RenderOptions::default()).unwrap();
    assert_finite(&r.film, backend.name());
    r
}

pub(crate) fn center(r: &Render) -> Rgb {
    r.film.pixel(r.film.width() / 2, r.film.height() / 2)
}

pub(crate) fn assert_close(got: Rgb, want: Rgb, rel: f32, what: &str) {
    let err = ((got - want).abs() / want.abs().max(Rgb::splat(1e-30))).max_element();
    assert!(err <= rel, "{what}: got {got:?}, want {want:?} (relative error {err:e} > {rel:e})");
}

// ---------------------------------------------------------------- direct lighting

/// A Lambertian plane z = 0 (ρ = 0.5) seen head-on through a tiny orthographic view,
/// lit by `light`.
fn lit_plane(light: Light, acne: AcneMethod) -> Scene {
    let mut s = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 1e-5), 3, 4);
    add(&mut s, mesh(square(Vec3::ZERO, Vec3::Z, 10.0)), lambert(0.5));
    s.lights.push(light);
    s.settings.acne = acne;
    s
}

#[test]
fn diffuse_plane_equals_rho_over_pi_times_irradiance() {
    // L = ρ/π · I·cosθ/d² for a point light at distance d, angle θ from the normal.
    for (theta, d) in [(0f32, 2.0f32), (60.0, 2.0), (30.0, 7.5)] {
        let t = theta.to_radians();
        let position = d * Vec3::new(t.sin(), 0.0, t.cos());
        let light =
            Light::Point { position, intensity: Rgb::new(3.0, 2.0, 1.0), range: None, illuminant: Illuminant::D65 };
        let want = 0.5 / PI * Rgb::new(3.0, 2.0, 1.0) * t.cos() / (d * d);
        for acne in [AcneMethod::Robust, AcneMethod::Epsilon(1e-4)] {
            let r = render(&lit_plane(light.clone(), acne));
            assert_close(center(&r), want, 2e-5, &format!("θ = {theta}°, d = {d}, {acne:?}"));
            assert_eq!(r.stats.shadow_rays, r.stats.camera_rays);
        }
    }
    // A spot light inside its inner cone gives the same; a directional light ρ/π·E·cosθ.
    let t = 60f32.to_radians();
    let position = 2.0 * Vec3::new(t.sin(), 0.0, t.cos());
    let spot = Light::Spot {
        position,
        direction: -position.normalize(),
        intensity: Rgb::splat(3.0),
        inner_cone: 0.2,
        outer_cone: 0.4,
        range: None,
        illuminant: Illuminant::D65,
    };
    assert_close(
        center(&render(&lit_plane(spot, AcneMethod::Robust))),
        Rgb::splat(0.5 / PI * 3.0 * 0.5 / 4.0),
        2e-5,
        "spot",
    );
    let sun = Light::Directional {
        direction: -position.normalize(),
        irradiance: Rgb::splat(2.0),
        illuminant: Illuminant::D65,
    };
    assert_close(center(&render(&lit_plane(sun, AcneMethod::Robust))), Rgb::splat(0.5 / PI * 2.0 * 0.5), 1e-5, "sun");
}

#[test]
fn perspective_camera_sees_the_same_radiance() {
    let light = Light::Point {
        position: Vec3::new(0.0, 0.0, 3.0),
        intensity: Rgb::ONE,
        range: None,
        illuminant: Illuminant::D65,
    };
    let mut s = lit_plane(light, AcneMethod::Robust);
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 1e-3));
    assert_close(center(&render(&s)), Rgb::splat(0.5 / PI / 9.0), 1e-5, "pinhole");
}

#[test]
fn occluded_and_backfacing_lights_give_nothing() {
    let light = Light::Point {
        position: Vec3::new(0.0, 0.0, 3.0),
        intensity: Rgb::ONE,
        range: None,
        illuminant: Illuminant::D65,
    };
    // Seen from behind, the light is on the plane's other side.
    let mut s = lit_plane(light.clone(), AcneMethod::Robust);
    s.camera = Some(ortho(Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 1e-5));
    let r = render(&s);
    assert_eq!((center(&r), r.stats.shadow_rays), (Rgb::ZERO, 0), "no shadow rays toward lights behind");
    // An occluder between the light and the plane; the camera sits under it.
    let mut s = lit_plane(light, AcneMethod::Robust);
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, 1.0), Vec3::Z, 0.5)), emitter(Rgb::ZERO));
    s.camera = Some(Camera::look_at(Vec3::new(0.0, 0.0, 0.5), Vec3::ZERO, Vec3::Y, 1e-3));
    assert_eq!(center(&render(&s)), Rgb::ZERO, "in the occluder's shadow");
}

#[test]
fn inverted_and_back_facing_shading_normals_shade_like_flat() {
    let light = Light::Point {
        position: Vec3::new(1.0, 0.0, 2.0),
        intensity: Rgb::ONE,
        range: None,
        illuminant: Illuminant::D65,
    };
    let flat = center(&render(&lit_plane(light.clone(), AcneMethod::Robust)));
    assert!(flat.x > 0.0);
    for normal in [-Vec3::Z, Vec3::X] {
        let mut s = lit_plane(light.clone(), AcneMethod::Robust);
        s.surfaces[0].normals = Some(vec![normal; 4]);
        assert_eq!(center(&render(&s)), flat, "vertex normals {normal}");
    }
}

// ---------------------------------------------------------------- mirrors

#[test]
fn mirror_plane_shows_ks_times_the_direct_view() {
    // A Lambertian wall x = −5 lit uniformly by a directional light from above and +X.
    let sun = Light::Directional {
        direction: Vec3::new(-1.0, -1.0, 0.0).normalize(),
        irradiance: Rgb::splat(3.0),
        illuminant: Illuminant::D65,
    };
    let mut direct = base(ortho(Vec3::new(0.0, 0.0, 0.0), -Vec3::X, 0.1), 5, 4);
    add(&mut direct, mesh(square(Vec3::new(-5.0, 0.0, 0.0), Vec3::X, 3.0)), lambert(0.6));
    direct.lights.push(sun);
    let want = center(&render(&direct));
    assert_close(want, Rgb::splat(0.6 / PI * 3.0 * std::f32::consts::FRAC_1_SQRT_2), 1e-5, "direct view");
    // The same wall seen in a 45° mirror at the origin from a camera on +Z.
    let mut seen = direct.clone();
    seen.camera = Some(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 0.1));
    let n = Vec3::new(-1.0, 0.0, 1.0).normalize();
    let m = TriangleMesh::new(
        vec![
            -0.5 * Vec3::Y - 0.5 * n.cross(Vec3::Y),
            -0.5 * Vec3::Y + 0.5 * n.cross(Vec3::Y),
            0.5 * Vec3::Y + 0.5 * n.cross(Vec3::Y),
            0.5 * Vec3::Y - 0.5 * n.cross(Vec3::Y),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    add(&mut seen, mesh(m), mirror(0.8));
    let r = render(&seen);
    assert_close(center(&r), 0.8 * want, 1e-5, "through the mirror");
    assert_eq!(r.stats.reflection_rays, r.stats.camera_rays);
}

/// A mirror sphere at the origin, seen head-on, with an emitter behind the camera.
fn mirror_sphere(max_depth: u32) -> Scene {
    let mut s = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 1e-4), 3, 1);
    add(&mut s, sphere(Vec3::ZERO, 1.0), mirror(0.7));
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, 10.0), -Vec3::Z, 5.0)), emitter(Rgb::new(2.0, 1.0, 0.5)));
    s.settings.max_depth = max_depth;
    s
}

#[test]
fn mirror_sphere_reflects_what_is_behind_the_camera() {
    let r = render(&mirror_sphere(1));
    assert_close(center(&r), 0.7 * Rgb::new(2.0, 1.0, 0.5), 1e-6, "depth 1");
    assert_eq!((r.stats.max_depth_reached, r.stats.depth_limited), (1, 0));
    // Depth 0: camera rays only; the mirror shows nothing, and the branch is counted.
    let r = render(&mirror_sphere(0));
    assert_eq!(center(&r), Rgb::ZERO);
    assert_eq!((r.stats.reflection_rays, r.stats.depth_limited), (0, r.stats.camera_rays));
    // Phong's mirror term (Whitted's kₛ on a shiny surface) traces the same ray; its
    // highlight and diffuse parts add nothing without lights.
    let mut s = mirror_sphere(1);
    let phong = Phong { diffuse: Rgb::splat(0.5), specular: Rgb::ONE, mirror: Rgb::splat(0.7), ..Phong::default() };
    s.materials[0].model = Model::Phong(phong);
    assert_close(center(&render(&s)), 0.7 * Rgb::new(2.0, 1.0, 0.5), 1e-6, "Phong mirror term");
}

#[test]
fn throughput_cutoff_stops_a_hall_of_mirrors() {
    // Two facing mirrors (ks = 0.5), the camera between them: weights 0.5, 0.25, 0.125,
    // then 0.0625 < cutoff 0.1 is cut, on every camera ray.
    let mut s = base(ortho(Vec3::ZERO, -Vec3::Z, 0.1), 4, 1);
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, -1.0), Vec3::Z, 2.0)), mirror(0.5));
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z, 2.0)), mirror(0.5));
    s.settings.throughput_cutoff = 0.1;
    let r = render(&s);
    let n = r.stats.camera_rays;
    assert_eq!((r.stats.reflection_rays, r.stats.cut_branches, r.stats.max_depth_reached), (3 * n, n, 3));
    s.settings.max_depth = 2;
    let r = render(&s);
    assert_eq!((r.stats.reflection_rays, r.stats.depth_limited, r.stats.max_depth_reached), (2 * n, n, 2));
}

// ---------------------------------------------------------------- a scene to look at

/// Floor, diffuse sphere and two lights, optionally with a dielectric sphere in front.
pub(crate) fn spheres_on_a_floor(glass_ior: Option<f32>) -> Scene {
    let mut s = base(Camera::look_at(Vec3::new(0.0, 1.5, 5.0), Vec3::new(0.0, 0.6, 0.0), Vec3::Y, 50.0), 48, 4);
    let (light, dark) = builtin::checker_floor(8, 1.0);
    add(&mut s, mesh(light), lambert(0.8));
    add(&mut s, mesh(dark), lambert(0.1));
    add(&mut s, sphere(Vec3::new(0.8, 0.7, -0.8), 0.7), lambert(0.6));
    if let Some(n) = glass_ior {
        add(&mut s, sphere(Vec3::new(-0.3, 0.8, 0.8), 0.8), dielectric(glass(n)));
    }
    s.lights.push(Light::Point {
        position: Vec3::new(-3.0, 5.0, 4.0),
        intensity: Rgb::splat(40.0),
        range: None,
        illuminant: Illuminant::D65,
    });
    s.lights.push(Light::Point {
        position: Vec3::new(4.0, 3.0, 1.0),
        intensity: Rgb::splat(10.0),
        range: None,
        illuminant: Illuminant::D65,
    });
    s.settings.transmissive_shadows = true;
    s
}

// ---------------------------------------------------------------- image formation

#[test]
fn renders_are_deterministic_whatever_the_threads_and_tiles() {
    let mut s = spheres_on_a_floor(Some(1.5));
    s.settings.threads = 1;
    let a = render(&s);
    s.settings.threads = 2;
    let options = RenderOptions { tile_size: 7, ..RenderOptions::default() };
    let b = integrator::render(&s, &options).unwrap();
    assert!(a.film == b.film, "threads and tiles changed the image");
    assert_eq!(a.stats.total_rays(), b.stats.total_rays());
    // Embree's packet kernels round differently from its single-ray kernel (the BVH
    // has no packets: identical there), so camera rays one by one agree only closely.
    let single = integrator::render(&s, &RenderOptions { camera_packets: false, ..RenderOptions::default() }).unwrap();
    let (rmse, off) = crate::util::compare(&a.film, &single.film);
    eprintln!("packets vs single camera rays: relative RMSE {rmse:.2e}, {:.3}% pixels off", 100.0 * off);
    assert!(rmse <= 1e-4 && off <= 0.005, "packets vs single rays: RMSE {rmse:e}, {off:e} of pixels off");
    if Backend::default_for_build() == Backend::Bvh {
        assert!(a.film == single.film);
    }
}

#[test]
fn a_cancelled_render_is_partial() {
    let cancel = Arc::new(AtomicBool::new(true));
    let options = RenderOptions { cancel: Some(cancel), ..RenderOptions::default() };
    let r = integrator::render(&spheres_on_a_floor(None), &options).unwrap();
    assert!(!r.is_complete());
    assert_eq!(r.stats.tiles_done, 0);
    assert!(r.film.pixels().iter().all(|p| *p == Rgb::ZERO));
}

#[test]
fn scenes_without_a_camera_are_framed() {
    let mut s = base(ortho(Vec3::ZERO, -Vec3::Z, 1.0), 9, 1);
    s.camera = None;
    add(&mut s, sphere(Vec3::new(10.0, 20.0, 30.0), 2.0), emitter(Rgb::splat(0.25)));
    assert_eq!(center(&render(&s)), Rgb::splat(0.25));
}

#[test]
fn invalid_settings_are_refused() {
    let mut s = spheres_on_a_floor(None);
    s.settings.spp = 0;
    assert!(integrator::render(&s, &RenderOptions::default()).is_err());
    let mut s = spheres_on_a_floor(None);
    s.surfaces[0].material = 99;
    let e = integrator::render(&s, &RenderOptions::default()).unwrap_err().to_string();
    assert!(e.contains("material 99"), "{e}");
}

#[test]
fn backends_render_the_same_image() {
    // Tolerance: relative RMSE ≤ 1e-4 and ≤ 0.1% of pixels off by more than 1/255 in
    // sRGB (measured: RMSE ~5e-7, no pixel off). The backends' triangle tests round
    // differently (t agrees to ~1e-6 relative), so a sample within rounding of an edge
    // may pick the neighbouring triangle or slip through, and glass paths carry tiny
    // direction differences over several bounces; everything else is identical.
    let mut showcase = builtin::showcase();
    (showcase.settings.width, showcase.settings.height) = (160, 120);
    let mut meshes = spheres_on_a_floor(None);
    add(&mut meshes, mesh(generate::icosphere(Vec3::new(-0.3, 0.8, 0.8), 0.8, 3)), dielectric(glass(1.5)));
    for (name, scene) in [("showcase", showcase), ("icosphere", meshes)] {
        let renders: Vec<_> = Backend::available().iter().map(|&b| (b, render_on(&scene, b))).collect();
        if renders.len() < 2 {
            eprintln!("NOTICE: backends_render_the_same_image: only {} in this build", renders[0].0);
        }
        for pair in renders.windows(2) {
            let ((ba, a), (bb, b)) = (&pair[0], &pair[1]);
            let (rmse, off) = crate::util::compare(&a.film, &b.film);
            eprintln!("{name}: {ba} vs {bb}: relative RMSE {rmse:.2e}, {:.3}% pixels off by > 1/255", 100.0 * off);
            assert!(rmse <= 1e-4 && off <= 0.001, "{name}: {ba} vs {bb}: RMSE {rmse:e}, {off:e} of pixels off");
        }
    }
}

#[test]
fn robust_offsets_never_rehit_with_any_backend() {
    // Soups of small triangles at scales 10⁻⁶…10⁶: from a hit on each, rays in random
    // directions must not hit the same triangle again.
    for exp in [-6i32, -3, 0, 3, 6] {
        let scale = 10f32.powi(exp);
        let mut soup = generate::triangle_soup(300, 0.05, exp as u64 + 100);
        for p in &mut soup.positions {
            *p = (*p + Vec3::new(0.3, -0.2, 0.1)) * scale;
        }
        let shapes = [mesh(soup.clone())];
        let scene = Scene { shapes: shapes.to_vec(), ..Scene::default() };
        for &backend in Backend::available() {
            let accel = accel::build(&shapes, &AccelOptions { backend, ..AccelOptions::default() }).unwrap();
            let mut rng = snell::geom::SplitMix64(7);
            let mut rehits = 0;
            for (i, &[a, b, c]) in soup.indices.iter().enumerate() {
                let (pa, pb, pc) = (soup.positions[a as usize], soup.positions[b as usize], soup.positions[c as usize]);
                let target = (pa + pb + pc) / 3.0;
                let o = target + 2.0 * scale * rng.unit_vector();
                let Some(hit) = accel.intersect(&snell::geom::Ray::new(o, target - o)) else { continue };
                if hit.prim_id as usize != i {
                    continue;
                }
                let sp = scene.surface_point(&snell::geom::Ray::new(o, target - o), &hit);
                for _ in 0..50 {
                    let ray = snell::geom::spawn_ray(sp.p, sp.p_error, sp.ng, rng.unit_vector(), AcneMethod::Robust);
                    rehits += usize::from(accel.intersect(&ray).is_some_and(|h| h.prim_id as usize == i));
                }
            }
            assert_eq!(rehits, 0, "{backend} at scale 1e{exp}");
        }
    }
}

// ---------------------------------------------------------------- warnings

/// What a render approximates comes back in its warnings (the library prints nothing);
/// a render on a structure the caller built has none about the build.
#[test]
fn render_warnings_say_what_was_approximated() {
    let mut s = base(Camera::look_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y, 40.0), 8, 4);
    add(&mut s, sphere(Vec3::ZERO, 1.0), lambert(0.5));
    s.lights.push(Light::Point {
        position: Vec3::new(0.0, 2.0, 2.0),
        intensity: Rgb::splat(5.0),
        range: None,
        illuminant: Illuminant::D65,
    });
    s.settings.accel = Some(Backend::Bvh);
    assert_eq!(render(&s).warnings, Vec::<String>::new());
    (s.settings.spp, s.settings.quality) = (5, BuildQuality::Low);
    let spp = "spp 5 is not a square: 9 samples per pixel are taken (3×3 stratified)";
    assert_eq!(render(&s).warnings, [spp, "quality low: the BVH has no faster build, so it is built as at medium"]);
    assert_eq!(render_on(&s, Backend::Bvh).warnings, [spp]);
}
