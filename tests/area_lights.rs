//! Area lights against analytic answers: a Lambertian point under a disk, a sphere and
//! a rectangle; what rays see of a light (front and back); shadows; determinism and
//! both backends; scene-file syntax and errors.

use std::f64::consts::PI;

use glam::Vec3;
use snell::accel::Backend;
use snell::color::Rgb;
use snell::scene::Scene;
use snell::scene::settings::SpectralMode;
use snell::shading::area_light::{AreaLight, AreaShape};
use snell::shading::light::{Illuminant, Light};

use crate::render::{add, assert_close, base, center, cuboid, lambert, mesh, mirror, ortho, render, render_on, square};
use crate::util::{load_warned, toml_error};

const RHO: f32 = 0.5;

fn area(shape: AreaShape, radiance: f32, samples: u32) -> Light {
    Light::Area(AreaLight {
        shape,
        radiance: Rgb::new(radiance, 0.5 * radiance, 0.25 * radiance),
        samples,
        illuminant: Illuminant::D65,
    })
}

/// A Lambertian plane z = 0 (ρ = 0.5) seen head-on at its origin through a tiny
/// orthographic view, 2×2 pixels of 16 samples, lit by `light`.
fn lit_plane(light: Light) -> Scene {
    let mut s = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 1e-5), 2, 16);
    add(&mut s, mesh(square(Vec3::ZERO, Vec3::Z, 100.0)), lambert(RHO));
    s.lights.push(light);
    s
}

fn want(radiance: f32, e_over_l: f64) -> Rgb {
    // L_o = ρ/π · E, E = L·(E/L).
    Rgb::new(radiance, 0.5 * radiance, 0.25 * radiance) * (f64::from(RHO) / PI * e_over_l) as f32
}

#[test]
fn area_disk_light_on_its_axis_gives_rho_l_r2_over_r2_plus_h2() {
    // E = π·L·r²/(r² + h²), so L_o = ρ·L·r²/(r² + h²). 64 samples × 16 camera samples,
    // each set rotated its own way: 1024 stratified samples, within 1e-3.
    for (r, h) in [(1.0f32, 2.0f32), (0.25, 1.0), (3.0, 0.5), (0.5, 8.0)] {
        let disk = AreaShape::Disk { center: Vec3::new(0.0, 0.0, h), normal: -Vec3::Z, radius: r };
        let mut scene = lit_plane(area(disk, 10.0, 64));
        // [render] light_samples overrides every light's own: 8 shadow rays per sample.
        scene.settings.light_samples = Some(8);
        let eight = render(&scene);
        scene.settings.light_samples = None;
        let rendered = render(&scene);
        assert!(eight.stats.shadow_rays <= 8 * eight.stats.camera_rays, "light_samples = 8");
        assert!(eight.stats.shadow_rays > 6 * eight.stats.camera_rays, "light_samples = 8");
        let e_over_l = PI * f64::from(r * r) / f64::from(r * r + h * h);
        assert_close(center(&rendered), want(10.0, e_over_l), 1e-3, &format!("disk r {r}, h {h}"));
        // One shadow ray per sample; from closer than its radius, none for the samples
        // of the bounding square that miss the disk.
        let rays = rendered.stats.shadow_rays;
        if h > r {
            assert_eq!(rays, 64 * rendered.stats.camera_rays, "one shadow ray per sample");
        } else {
            assert!(rays < 64 * rendered.stats.camera_rays && rays > 48 * rendered.stats.camera_rays, "{rays}");
        }
    }
}

#[test]
fn area_sphere_light_gives_pi_l_r2_over_d2_at_normal_incidence() {
    for (r, d) in [(1.0f32, 3.0f32), (0.1, 1.0), (0.01, 20.0)] {
        let sphere = AreaShape::Sphere { center: Vec3::new(0.0, 0.0, d), radius: r };
        let mut s = lit_plane(area(sphere, 4.0, 16));
        s.camera = Some(ortho(Vec3::new(0.0, 0.0, 0.5), -Vec3::Z, 1e-5)); // under the light
        let rendered = render(&s);
        let e_over_l = PI * f64::from(r * r) / f64::from(d * d);
        assert_close(center(&rendered), want(4.0, e_over_l), 1e-3, &format!("sphere r {r}, d {d}"));
        // Its solid angle, exactly: 2π(1 − √(1 − r²/d²)).
        let omega = 2.0 * PI * (1.0 - (1.0 - f64::from(r * r) / f64::from(d * d)).sqrt());
        assert!((sphere.solid_angle(Vec3::ZERO) - omega).abs() <= 1e-6 * omega, "solid angle");
    }
}

#[test]
fn area_rectangle_light_gives_its_form_factor() {
    // A centred a×a square at height h: E/L = 2[X/√(1+X²)·atan(X/√(1+X²))] with X = a/2h
    // per quarter, four quarters.
    for (a, h) in [(1.0f32, 1.0f32), (4.0, 0.5), (0.5, 6.0)] {
        let quad = AreaShape::Quad {
            corner: Vec3::new(-a / 2.0, -a / 2.0, h),
            edge0: Vec3::new(0.0, a, 0.0),
            edge1: Vec3::new(a, 0.0, 0.0),
        };
        let x = f64::from(a / 2.0 / h);
        let s = (1.0 + x * x).sqrt();
        let e_over_l = 4.0 * (x / s * (x / s).atan());
        let rendered = render(&lit_plane(area(quad, 2.0, 16)));
        // Uniform in solid angle, the samples still carry cosθ at the point (down to
        // 0.24 at the corners of the largest square): 16 × 16 samples for 2e-3.
        assert_close(center(&rendered), want(2.0, e_over_l), 2e-3, &format!("square a {a}, h {h}"));
    }
}

#[test]
fn area_lights_in_spectral_transport_match_rgb() {
    let disk = AreaShape::Disk { center: Vec3::new(0.0, 0.0, 1.0), normal: -Vec3::Z, radius: 0.5 };
    let mut s =
        lit_plane(Light::Area(AreaLight { shape: disk, radiance: Rgb::ONE, samples: 16, illuminant: Illuminant::D65 }));
    let rgb = center(&render(&s));
    s.settings.spectral = SpectralMode::Wavelengths(16);
    let spectral = center(&render(&s));
    // A white light on grey: the same up to the spectral transport's own white (2%).
    assert!((spectral - rgb).abs().max_element() <= 2e-2 * rgb.max_element(), "{spectral} vs {rgb}");
    let exact = (f64::from(RHO) * 0.25 / 1.25) as f32;
    assert!((rgb.x - exact).abs() < 1e-3 * exact, "{rgb}");
}

#[test]
fn area_lights_are_seen_from_their_emitting_side_and_cast_no_shadows() {
    // Looking straight at a quad light's front: its radiance, exactly; from behind the
    // camera sees the grey wall beyond it, lit by nothing (the light faces away).
    let quad = AreaShape::Quad { corner: Vec3::new(-1.0, -1.0, 0.0), edge0: Vec3::X * 2.0, edge1: Vec3::Y * 2.0 };
    let mut s = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 0.5), 4, 4);
    s.lights.push(area(quad, 3.0, 4));
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, -2.0), Vec3::Z, 10.0)), lambert(RHO));
    let front = render(&s);
    assert!(front.film.pixels().iter().all(|&p| p == Rgb::new(3.0, 1.5, 0.75)), "{:?}", front.film.pixel(0, 0));
    assert_eq!(front.stats.shadow_rays, 0, "nothing behind the light's front is shaded");
    // From behind, the light is transparent: the camera sees the environment beyond.
    let mut behind = base(ortho(Vec3::new(0.0, 0.0, -5.0), Vec3::Z, 0.5), 4, 4);
    behind.lights.push(area(quad, 3.0, 4));
    behind.environment = Some(snell::shading::environment::Environment::color(Rgb::new(0.1, 0.2, 0.3)));
    let back = render(&behind);
    assert!(back.film.pixels().iter().all(|&p| p == Rgb::new(0.1, 0.2, 0.3)), "{:?}", back.film.pixel(0, 0));
    // A mirror facing the light shows it.
    let mut m = base(ortho(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 0.5), 4, 1);
    let facing_mirror =
        AreaShape::Quad { corner: Vec3::new(-1.0, -1.0, 1.0), edge0: Vec3::Y * 2.0, edge1: Vec3::X * 2.0 };
    m.lights.push(area(facing_mirror, 3.0, 4));
    add(&mut m, mesh(square(Vec3::ZERO, Vec3::Z, 10.0)), mirror(0.5));
    // The camera looks through the light's back and sees it again in the mirror.
    let seen = render(&m);
    assert!(seen.film.pixels().iter().all(|&p| p == Rgb::new(1.5, 0.75, 0.375)), "{:?}", seen.film.pixel(0, 0));
    // A box between the plane and a disk blocks it entirely; beside it, light.
    let disk = AreaShape::Disk { center: Vec3::new(0.0, 0.0, 3.0), normal: -Vec3::Z, radius: 0.5 };
    let mut shadowed = lit_plane(area(disk, 10.0, 16));
    add(&mut shadowed, mesh(cuboid(Vec3::new(-1.0, -1.0, 1.0), Vec3::new(1.0, 1.0, 1.5))), lambert(RHO));
    shadowed.camera = Some(ortho(Vec3::new(0.0, 0.0, 0.5), -Vec3::Z, 1e-5));
    assert_eq!(center(&render(&shadowed)), Rgb::ZERO, "in the umbra");
}

#[test]
fn area_light_renders_are_deterministic_and_agree_across_backends() {
    let mut s = snell::scene::builtin::showcase_area();
    (s.settings.width, s.settings.height, s.settings.spp) = (64, 48, 4);
    s.settings.threads = 1;
    let one = render(&s);
    s.settings.threads = 2;
    let two = render(&s);
    assert!(one.film.pixels() == two.film.pixels(), "the same bits on 1 and 2 threads");
    // Both backends answer the same shadow rays: the same image up to the rare
    // ray that grazes an edge.
    let backends = Backend::available();
    if backends.len() > 1 {
        let a = render_on(&s, backends[0]).film;
        let b = render_on(&s, backends[1]).film;
        let (rmse, off) = crate::util::compare(&a, &b);
        assert!(
            rmse < 1e-3 && off < 1e-3,
            "{} vs {}: relative RMSE {rmse}, {off} of pixels off",
            backends[0],
            backends[1]
        );
    }
}

#[test]
fn batched_shadow_rays_give_the_bits_of_single_rays() {
    // Shadow rays are answered together, by Embree as packets: each light's samples from
    // a shading point, and the shadow rays of a whole pixel toward one light (grouped
    // by depth) once its samples are shaded; with packets off (width 1), one by one.
    // The showcase under its area lights, the Cornell box lit by its panel, and under
    // point lights the showcase and the lecture's spheres at 16 samples per pixel: the
    // same pixels either way. (Our BVH's batch traversal is checked against its single
    // rays in its own tests.) 16 samples per light: two packets of 8.
    let mut area = snell::scene::builtin::showcase_area();
    (area.settings.width, area.settings.height, area.settings.spp) = (48, 36, 4);
    area.settings.light_samples = Some(16);
    let scene = |name: &str| crate::util::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap();
    let mut cornell = scene("scenes/cornell-box.toml");
    (cornell.settings.width, cornell.settings.height, cornell.settings.spp) = (32, 32, 1);
    cornell.settings.light_samples = Some(13);
    let mut showcase = snell::scene::builtin::showcase();
    (showcase.settings.width, showcase.settings.height, showcase.settings.spp) = (40, 30, 16);
    let mut spheres = scene("scenes/lecture-spheres.toml");
    (spheres.settings.width, spheres.settings.height, spheres.settings.spp) = (40, 40, 16);
    for (name, s) in
        [("showcase-area", &area), ("cornell-box", &cornell), ("showcase", &showcase), ("spheres", &spheres)]
    {
        for backend in Backend::available().iter().copied().filter(|b| b.name() != "bvh") {
            let film = |width: Option<usize>| {
                let options = snell::accel::AccelOptions {
                    backend,
                    packet_width: width,
                    ..snell::integrator::accel_options(&s.settings)
                };
                let accel = snell::accel::build(&s.shapes, &options).unwrap();
                // Camera rays one by one in both, so that only the shadow rays differ.
                let single_camera = snell::integrator::RenderOptions { camera_packets: false, ..Default::default() };
                let r = snell::integrator::render_with(s, accel.as_ref(), &single_camera).unwrap();
                (r.film, r.stats)
            };
            let (batched, stats) = film(None);
            let (single, single_stats) = film(Some(1));
            assert!(batched.pixels() == single.pixels(), "{name} on {backend}");
            assert_eq!(stats.shadow_rays, single_stats.shadow_rays, "{name} on {backend}");
            // Most rays went in batches, none without packets.
            assert!(stats.batched_shadow_rays * 2 > stats.shadow_rays, "{name}: {stats:?}");
            assert_eq!(single_stats.batched_shadow_rays, 0, "{name}");
        }
    }
}

#[test]
fn area_light_half_hidden_by_an_edge_gives_half_its_light() {
    // A half-plane x < 0 at height h/2 over the point under a disk's centre hides the
    // half of the disk with x < 0: exactly half the irradiance, the middle of the
    // penumbra a point light cannot have.
    let (r, h) = (0.5f32, 2.0f32);
    let disk = AreaShape::Disk { center: Vec3::new(0.0, 0.0, h), normal: -Vec3::Z, radius: r };
    let mut s = lit_plane(area(disk, 10.0, 256));
    let edge = crate::render::quad([
        Vec3::new(-10.0, -10.0, h / 2.0),
        Vec3::new(0.0, -10.0, h / 2.0),
        Vec3::new(0.0, 10.0, h / 2.0),
        Vec3::new(-10.0, 10.0, h / 2.0),
    ]);
    add(&mut s, mesh(edge), lambert(RHO));
    s.camera = Some(ortho(Vec3::new(0.0, 0.0, 0.5), -Vec3::Z, 1e-5));
    let e_over_l = 0.5 * PI * f64::from(r * r) / f64::from(r * r + h * h);
    assert_close(center(&render(&s)), want(10.0, e_over_l), 1e-2, "half the disk");
}

#[test]
fn area_lights_in_scene_files_and_their_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("ok.toml");
    std::fs::write(
        &p,
        "[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n\
         [[light]]\ntype = \"quad\"\ncorner = [0, 2, 0]\nedges = [[0, 0, 1], [1, 0, 0]]\nradiance = [1, 2, 3]\nsamples = 9\n\
         [[light]]\ntype = \"disk\"\ncenter = [0, 3, 0]\nnormal = [0, -2, 0]\nradius = 0.5\npower = 100\ncolor = 0.5\n\
         [[light]]\ntype = \"sphere\"\ncenter = [1, 1, 1]\nradius = 2\nradiance = 1\ntemperature = 3000\n",
    )
    .unwrap();
    let (s, _) = load_warned(&p).unwrap();
    let quad = AreaShape::Quad { corner: Vec3::new(0.0, 2.0, 0.0), edge0: Vec3::Z, edge1: Vec3::X };
    assert_eq!(
        s.lights[0],
        Light::Area(AreaLight {
            shape: quad,
            radiance: Rgb::new(1.0, 2.0, 3.0),
            samples: 9,
            illuminant: Illuminant::D65
        })
    );
    let Light::Area(disk) = &s.lights[1] else { panic!("an area light") };
    assert_eq!(disk.shape, AreaShape::Disk { center: Vec3::new(0.0, 3.0, 0.0), normal: -Vec3::Y, radius: 0.5 });
    // Φ = π·L·A: L = 0.5·100/(π·π/4).
    assert!((disk.radiance.x - 200.0 / (std::f32::consts::PI.powi(2))).abs() < 1e-4);
    assert_eq!(disk.samples, snell::shading::area_light::DEFAULT_LIGHT_SAMPLES);
    assert_eq!(s.lights[2].illuminant(), Illuminant::Blackbody(3000.0));
    let d = tmp.path();
    let light = |body: &str| {
        toml_error(d, &format!("[[light]]\n{body}[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n"))
    };
    assert_eq!(
        light("type = \"quad\"\ncorner = [0, 0, 0]\nedges = [[1, 0, 0], [2, 0, 0]]\nradiance = 1\n"),
        "s.toml:1:1: quad light: the corner and edges must be finite, the edges neither zero nor parallel"
    );
    assert_eq!(
        light("type = \"disk\"\ncenter = [0, 0, 0]\nnormal = [0, 1, 0]\nradius = 1\nradiance = 1\npower = 2\n"),
        "s.toml:1:1: disk light: give `radiance` or `power`, not both"
    );
    assert_eq!(
        light("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n"),
        "s.toml:1:1: sphere light: give `radiance` (W/(sr·m²)) or `power` (W)"
    );
    assert_eq!(
        light("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1\nradiance = 1\n"),
        "s.toml:1:1: sphere light: the centre must be finite, the radius positive"
    );
    assert_eq!(
        light("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nradiance = 1\nsamples = 0\n"),
        "s.toml:1:1: sphere light: samples 0: give 1 to 4096"
    );
    assert_eq!(
        light("type = \"disk\"\ncenter = [0, 0, 0]\nnormal = [0, 0, 0]\nradius = 1\npower = -5\n"),
        "s.toml:1:1: disk light: the centre must be finite, the normal not zero, the radius positive"
    );
    assert_eq!(
        light("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nradiance = -1\n"),
        "s.toml:1:1: sphere light: radiance and power must be finite and not negative"
    );
}
