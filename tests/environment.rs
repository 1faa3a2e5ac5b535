//! The environment: its equirectangular mapping pinned by a synthetic map with one colour
//! per octant, its rotation, constant skies seen by camera rays and mirrors in RGB and
//! spectral transport, scene-file syntax and errors, bad images.

use std::path::Path;

use glam::Vec3;
use snell::color::Rgb;
use snell::film::Film;
use snell::integrator::{self, RenderOptions};
use snell::memory::Limits;
use snell::scene::settings::SpectralMode;
use snell::scene::{Camera, Scene};
use snell::shading::environment::{Environment, EnvironmentMap, EnvironmentSource, equirect_uv};

use crate::util::{load, toml_error};

/// The colour a map of [`octant_map`] has in the octant of `d`: 2 on each axis where
/// the direction's component is positive, 0.5 where it is negative.
fn octant_colour(d: Vec3) -> Rgb {
    let c = |x: f32| if x > 0.0 { 2.0 } else { 0.5 };
    Rgb::new(c(d.x), c(d.y), c(d.z))
}

/// A 12×6 equirectangular EXR written by the inverse of the documented mapping: each
/// texel has the [`octant_colour`] of the direction through its centre. Twelve columns
/// of 30° put the diagonals' azimuths (45° + k·90°) at texel centres, and six rows of
/// 30° keep the rows a diagonal's lookup blends within one hemisphere.
fn octant_map(dir: &Path) -> std::path::PathBuf {
    let (w, h) = (12, 6);
    let mut film = Film::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = ((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let (phi, theta) = ((u - 0.5) * std::f32::consts::TAU, v * std::f32::consts::PI);
            let d = Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos());
            assert!((equirect_uv(d).x.rem_euclid(1.0) - u).abs() < 1e-6, "the mapping inverts");
            film.set_pixel(x, y, octant_colour(d));
        }
    }
    let path = dir.join("octants.exr");
    film.write(&path).unwrap();
    path
}

fn image(path: &Path, rotation: f32) -> EnvironmentMap {
    let env =
        Environment { source: EnvironmentSource::Image(path.to_path_buf()), intensity: 1.0, rotation, light: None };
    EnvironmentMap::load(&env, &Limits::new(None, None)).unwrap()
}

const DIAGONALS: [[f32; 3]; 8] = [
    [1.0, 1.0, 1.0],
    [1.0, 1.0, -1.0],
    [1.0, -1.0, 1.0],
    [1.0, -1.0, -1.0],
    [-1.0, 1.0, 1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [-1.0, -1.0, -1.0],
];

#[test]
fn environment_mapping_puts_each_octant_where_the_convention_says() {
    let tmp = tempfile::tempdir().unwrap();
    let map = image(&octant_map(tmp.path()), 0.0);
    for d in DIAGONALS.map(|d| Vec3::from(d).normalize()) {
        assert_eq!(map.radiance(d, 0.0), octant_colour(d), "looking along {d}");
    }
    // The centre column faces −Z: just right of it (toward +X, a little up) is the
    // (+x, +y, −z) octant's colour; the top row is the sky's (+y) half, the seam +Z.
    assert_eq!(map.radiance(Vec3::new(0.3, 0.6, -1.0).normalize(), 0.0), Rgb::new(2.0, 2.0, 0.5));
    assert_eq!(map.radiance(Vec3::new(-0.3, -0.6, 1.0).normalize(), 0.0), Rgb::new(0.5, 0.5, 2.0));
    // Rotated by 90° (counter-clockwise seen from above): what the map has along m
    // appears along R_y(90°)·m, +X turning to −Z.
    let turned = image(&octant_map(tmp.path()), 90.0);
    let ry90 = |m: Vec3| Vec3::new(m.z, m.y, -m.x);
    assert!((ry90(Vec3::X) - Vec3::NEG_Z).length() < 1e-7);
    for m in DIAGONALS.map(|d| Vec3::from(d).normalize()) {
        assert_eq!(turned.radiance(ry90(m), 0.0), octant_colour(m), "the map's {m}");
    }
}

/// A scene of one small sphere behind the camera, which looks along `look`: every
/// camera ray leaves the scene.
fn empty_sky(look: Vec3, env: Environment, spectral: SpectralMode) -> Scene {
    let mut s = load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glass-sphere.toml")).unwrap();
    let eye = Vec3::new(0.0, 100.0, 0.0);
    s.camera = Some(Camera::look_at(eye, eye + look, if look.y.abs() > 0.9 { Vec3::Z } else { Vec3::Y }, 1.0));
    s.environment = Some(env);
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (4, 4, 4, 2);
    s.settings.spectral = spectral;
    s
}

#[test]
fn environment_camera_rays_that_leave_see_it_in_both_transports() {
    // A constant sky of (0.2, 0.5, 1.0) × 2: every pixel, exactly, in RGB.
    let sky = Environment { intensity: 2.0, ..Environment::color(Rgb::new(0.2, 0.5, 1.0)) };
    let r = integrator::render(&empty_sky(Vec3::NEG_Z, sky.clone(), SpectralMode::Rgb), &RenderOptions::default());
    let r = r.unwrap();
    assert!(r.film.pixels().iter().all(|&p| p == Rgb::new(0.4, 1.0, 2.0)), "{:?}", &r.film.pixels()[..2]);
    // Spectral: white stays white (RGB upsampled as an illuminant, as emission is).
    let white = Environment::color(Rgb::ONE);
    let r =
        integrator::render(&empty_sky(Vec3::NEG_Z, white, SpectralMode::Wavelengths(16)), &RenderOptions::default());
    for p in r.unwrap().film.pixels() {
        assert!((*p - Rgb::ONE).abs().max_element() < 2e-2, "spectral white: {p}");
    }
    // Through the map: a camera looking along a diagonal sees that octant's colour.
    let tmp = tempfile::tempdir().unwrap();
    let path = octant_map(tmp.path());
    for d in DIAGONALS.map(|d| Vec3::from(d).normalize()) {
        let env =
            Environment { source: EnvironmentSource::Image(path.clone()), intensity: 1.0, rotation: 0.0, light: None };
        let r = integrator::render(&empty_sky(d, env, SpectralMode::Rgb), &RenderOptions::default()).unwrap();
        let centre = r.film.pixel(2, 2);
        assert_eq!(centre, octant_colour(d), "looking along {d}");
    }
    // No environment: black, as before.
    let mut s = empty_sky(Vec3::NEG_Z, Environment::color(Rgb::ONE), SpectralMode::Rgb);
    s.environment = None;
    let r = integrator::render(&s, &RenderOptions::default()).unwrap();
    assert!(r.film.pixels().iter().all(|&p| p == Rgb::ZERO));
}

#[test]
fn environment_is_reflected_by_mirrors() {
    // The lecture's glass sphere over a checkerboard under a constant blue sky: the
    // sphere reflects and refracts it, the background is it.
    let mut s = load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glass-sphere.toml")).unwrap();
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.threads) = (48, 48, 1, 2);
    let black = integrator::render(&s, &RenderOptions::default()).unwrap().film;
    s.environment = Some(Environment::color(Rgb::new(0.0, 0.0, 3.0)));
    let sky = integrator::render(&s, &RenderOptions::default()).unwrap().film;
    // Where the camera saw black before it now sees the sky; nothing the lights lit
    // before got darker, and blue rose wherever it changed.
    let (mut sky_pixels, mut changed) = (0, 0);
    for (a, b) in black.pixels().iter().zip(sky.pixels()) {
        assert!(b.x >= a.x - 1e-6 && b.y >= a.y - 1e-6, "{a} → {b}");
        if a != b {
            changed += 1;
            assert!(b.z > a.z, "{a} → {b}");
        }
        sky_pixels += usize::from(*a == Rgb::ZERO && *b == Rgb::new(0.0, 0.0, 3.0));
    }
    assert!(sky_pixels > 100 && changed > sky_pixels, "{sky_pixels} sky pixels, {changed} changed");
}

const SPHERE: &str = "[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n";

#[test]
fn environment_in_scene_files_and_its_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sky.hdr"), d.join("sky.hdr")).unwrap();
    let p = d.join("ok.toml");
    std::fs::write(&p, format!("{SPHERE}[environment]\nfile = \"sky.hdr\"\nintensity = 0.5\nrotation = 30\n")).unwrap();
    let s = load(&p).unwrap();
    let want = Environment {
        source: EnvironmentSource::Image(d.join("sky.hdr")),
        intensity: 0.5,
        rotation: 30.0,
        light: None,
    };
    assert_eq!(s.environment, Some(want));
    std::fs::write(&p, format!("{SPHERE}[environment]\ncolor = 0.25\n")).unwrap();
    assert_eq!(load(&p).unwrap().environment, Some(Environment::color(Rgb::splat(0.25))));
    let env = |body: &str| toml_error(d, &format!("{SPHERE}[environment]\n{body}"));
    assert_eq!(env("color = 1\nfile = \"sky.hdr\"\n"), "s.toml:7:8: environment: give either `color` or `file`");
    assert_eq!(env("intensity = 2\n"), "s.toml:5:1: environment: give `color` or `file`");
    assert_eq!(env("color = -1\n"), "s.toml:6:9: environment: color [-1, -1, -1] must be finite and not negative");
    assert_eq!(
        env("color = 1\nintensity = -2\n"),
        "s.toml:7:13: environment: intensity -2 must be finite and not negative"
    );
    assert_eq!(env("file = \"none.hdr\"\n"), "s.toml:6:8: environment: 'none.hdr' not found");
    assert_eq!(
        env("colour = 1\n"),
        "s.toml:6:1: unknown field `colour`, expected one of `color`, `file`, `intensity`, `rotation`, `light`, `samples`"
    );
}

#[test]
fn environment_images_that_are_not_radiance_are_refused_at_render() {
    let tmp = tempfile::tempdir().unwrap();
    let mut film = Film::new(4, 2);
    film.set_pixel(1, 1, Rgb::new(f32::NAN, 0.0, 0.0));
    let nan = tmp.path().join("nan.exr");
    film.write(&nan).unwrap();
    let env = Environment { source: EnvironmentSource::Image(nan.clone()), intensity: 1.0, rotation: 0.0, light: None };
    let e = EnvironmentMap::load(&env, &Limits::new(None, None)).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: environment: texel (1, 1) is [NaN, 0, 0]: radiance must be finite and not negative",
            nan.display()
        )
    );
    let junk = tmp.path().join("junk.hdr");
    std::fs::write(&junk, b"#?RADIANCE\nnot an image").unwrap();
    let env = Environment { source: EnvironmentSource::Image(junk.clone()), ..env };
    let e = EnvironmentMap::load(&env, &Limits::new(None, None)).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}: environment: cannot decode the image: ", junk.display())), "{e}");
    // Over the per-texture budget: refused before decoding.
    let big = Limits { per_texture: 1000, ..Limits::new(None, None) };
    let env = Environment {
        source: EnvironmentSource::Image(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sky.hdr")),
        ..env
    };
    let e = EnvironmentMap::load(&env, &big).unwrap_err().to_string();
    assert!(
        e.contains(
            "the image 256×128 needs 682.7 KiB as linear float with its mip maps, over the per-texture budget of 1000 B"
        ),
        "{e}"
    );
}

#[test]
fn environment_images_count_in_the_memory_estimate() {
    let mut s = load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glass-sphere.toml")).unwrap();
    let limits = Limits::new(None, None);
    let without = integrator::memory::estimate(&s, &limits).unwrap().textures;
    let sky = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sky.hdr");
    s.environment =
        Some(Environment { source: EnvironmentSource::Image(sky), intensity: 1.0, rotation: 0.0, light: None });
    let with = integrator::memory::estimate(&s, &limits).unwrap().textures;
    // 256×128 and its pyramid down to 1×1, 16 B per texel.
    assert_eq!(with - without, snell::shading::texture::decode::pyramid_bytes(256, 128));
    s.environment = Some(Environment::color(Rgb::ONE));
    assert_eq!(integrator::memory::estimate(&s, &limits).unwrap().textures, without);
}
