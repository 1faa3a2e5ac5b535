//! The environment as a light: a Lambertian plane under a constant sky gets ρ·L, under
//! an image the ρ/π of the irradiance integrated over the map here; shadows; the
//! sampling density; scene-file syntax, errors and the default-lights rule.

use std::f64::consts::PI;
use std::path::Path;

use glam::Vec3;
use snell::color::Rgb;
use snell::film::Film;
use snell::memory::Limits;
use snell::scene::Scene;
use snell::scene::settings::SpectralMode;
use snell::shading::environment::{Environment, EnvironmentMap, EnvironmentSource, equirect_direction};
use snell::shading::environment_light::EnvironmentLight;

use crate::render::{add, assert_close, base, center, cuboid, lambert, mesh, ortho, render, square};
use crate::util::load_warned;

const RHO: f32 = 0.5;

/// A Lambertian plane y = 0 (ρ = 0.5) seen from above at its origin through a tiny
/// orthographic view, 2×2 pixels of 16 samples, under `env` and no light.
fn plane_under(env: Environment) -> Scene {
    let mut s = base(ortho(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y, 1e-5), 2, 16);
    add(&mut s, mesh(square(Vec3::ZERO, Vec3::Y, 1e3)), lambert(RHO));
    s.environment = Some(env);
    s
}

fn lighting(c: Rgb, samples: u32) -> Environment {
    Environment { light: Some(samples), ..Environment::color(c) }
}

#[test]
fn environment_light_gives_a_lambertian_plane_rho_times_l() {
    // Cosine-weighted samples of a constant sky: every one gives ρ/π·L·π/N.
    let r = render(&plane_under(lighting(Rgb::new(1.0, 2.0, 4.0), 8)));
    assert_close(center(&r), Rgb::new(1.0, 2.0, 4.0) * RHO, 1e-5, "ρ·L");
    assert_eq!(r.stats.shadow_rays, 8 * r.stats.camera_rays, "one shadow ray per direction");
    // Not a light: black (and no shadow rays).
    let r = render(&plane_under(Environment::color(Rgb::ONE)));
    assert_eq!((center(&r), r.stats.shadow_rays), (Rgb::ZERO, 0));
    // Spectral: white on grey stays ρ·L up to the transport's own white.
    let mut s = plane_under(lighting(Rgb::ONE, 8));
    s.settings.spectral = SpectralMode::Wavelengths(16);
    let got = center(&render(&s));
    assert!((got - Rgb::splat(RHO)).abs().max_element() < 2e-2 * RHO, "{got}");
}

#[test]
fn environment_light_is_shadowed() {
    // A roof over the point hides the sky above 45°: E = π·L·(1 − sin²45°)... the sky
    // below the roof's edge. A square roof of half-size 1 at height 1 covers the
    // solid angle of a unit square seen from a unit distance: the point gets the
    // irradiance of the whole sky minus the roof's form factor.
    let mut s = plane_under(lighting(Rgb::ONE, 256));
    add(&mut s, mesh(cuboid(Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 1.1, 1.0))), lambert(0.0));
    s.camera = Some(ortho(Vec3::new(0.0, 0.5, 0.0), -Vec3::Y, 1e-5));
    // E/L hidden by a centred 2×2 square at height 1: 4 quarters of the corner form
    // factor with X = Y = 1.
    let x = 1.0f64;
    let sx = (1.0 + x * x).sqrt();
    let hidden = 4.0 * 0.5 * (x / sx * (x / sx).atan() + x / sx * (x / sx).atan());
    let want = f64::from(RHO) / PI * (PI - hidden);
    assert_close(center(&render(&s)), Rgb::splat(want as f32), 1e-2, "the sky around the roof");
}

/// A 64×32 equirectangular sky: a bright disc (a sun) at 40° elevation toward -Z, a
/// gradient above the horizon and a dark ground.
fn synthetic_sky(dir: &Path) -> std::path::PathBuf {
    let (w, h) = (64, 32);
    let mut film = Film::new(w, h);
    let sun = Vec3::new(0.0, 40f32.to_radians().sin(), -40f32.to_radians().cos());
    for y in 0..h {
        for x in 0..w {
            let d = equirect_direction(glam::Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32));
            let c = if d.dot(sun) > 0.97 {
                Rgb::new(60.0, 55.0, 40.0)
            } else if d.y > 0.0 {
                Rgb::new(0.3, 0.5, 1.0) * (0.5 + d.y)
            } else {
                Rgb::splat(0.05)
            };
            film.set_pixel(x, y, c);
        }
    }
    let path = dir.join("sky.exr");
    film.write(&path).unwrap();
    path
}

/// ∫ L(ω) max(0, ω·y) dω over the map, by the midpoint rule on a 512×256 grid of
/// directions (each of solid angle sinθ·Δθ·Δφ).
fn irradiance_up(map: &EnvironmentMap) -> Rgb {
    let (n_phi, n_theta) = (512, 256);
    let mut e = glam::DVec3::ZERO;
    for j in 0..n_theta {
        let theta = PI * (j as f64 + 0.5) / n_theta as f64;
        for i in 0..n_phi {
            let phi = 2.0 * PI * (i as f64 + 0.5) / n_phi as f64;
            let d = Vec3::new((theta.sin() * phi.sin()) as f32, theta.cos() as f32, (-theta.sin() * phi.cos()) as f32);
            let cos = theta.cos().max(0.0);
            let domega = theta.sin() * (PI / n_theta as f64) * (2.0 * PI / n_phi as f64);
            e += map.radiance(d, 0.0).as_dvec3() * cos * domega;
        }
    }
    e.as_vec3()
}

#[test]
fn environment_light_from_an_image_matches_its_integrated_irradiance() {
    let tmp = tempfile::tempdir().unwrap();
    let path = synthetic_sky(tmp.path());
    for rotation in [0.0, 70.0] {
        let env =
            Environment { source: EnvironmentSource::Image(path.clone()), intensity: 1.0, rotation, light: Some(64) };
        let map = EnvironmentMap::load(&env, &Limits::new(None, None)).unwrap();
        let want = irradiance_up(&map) * (RHO / std::f32::consts::PI);
        let got = center(&render(&plane_under(env)));
        // 64 directions × 16 camera samples, importance-sampled toward the sun: 1%.
        assert_close(got, want, 1e-2, &format!("rotation {rotation}"));
        // The density is where the light is: the sun's direction (turned with the map)
        // is far likelier than the ground.
        let light = EnvironmentLight::new(&map, 64);
        let turn = |d: Vec3| {
            let (s, c) = rotation.to_radians().sin_cos();
            Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
        };
        let sun = turn(Vec3::new(0.0, 40f32.to_radians().sin(), -40f32.to_radians().cos()));
        let (p_sun, p_ground) = (light.pdf(sun).unwrap(), light.pdf(-Vec3::Y * 0.9 + Vec3::X * 0.1).unwrap());
        assert!(p_sun > 100.0 * p_ground, "pdf toward the sun {p_sun}, the ground {p_ground}");
        assert!(map.radiance(sun, 0.0).x > 50.0, "the sun is where the rotation puts it");
    }
}

#[test]
fn environment_light_in_scene_files_and_the_default_lights() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("s.toml");
    let sphere = "[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n";
    std::fs::write(&p, format!("{sphere}[environment]\ncolor = 1\nlight = true\nsamples = 9\n")).unwrap();
    let (s, _) = load_warned(&p).unwrap();
    assert_eq!(s.environment.as_ref().and_then(|e| e.light), Some(9));
    assert!(s.lights.is_empty(), "an environment that lights the scene replaces the default lights");
    std::fs::write(&p, format!("{sphere}[environment]\ncolor = 1\nlight = true\n")).unwrap();
    let (s, _) = load_warned(&p).unwrap();
    assert_eq!(
        s.environment.and_then(|e| e.light),
        Some(snell::shading::environment_light::DEFAULT_ENVIRONMENT_SAMPLES)
    );
    std::fs::write(&p, format!("{sphere}[environment]\ncolor = 1\n")).unwrap();
    let (s, _) = load_warned(&p).unwrap();
    assert_eq!(s.lights.len(), 2, "a backdrop alone keeps the key and fill lights");
    let error = |body: &str| {
        std::fs::write(&p, format!("{sphere}[environment]\ncolor = 1\n{body}")).unwrap();
        load_warned(&p).unwrap_err().to_string().replacen(&p.display().to_string(), "s.toml", 1)
    };
    assert_eq!(error("samples = 4\n"), "s.toml:7:11: environment: `samples` counts the directions of `light = true`");
    assert_eq!(error("light = true\nsamples = 0\n"), "s.toml:8:11: environment: samples 0: give 1 to 4096");
}
