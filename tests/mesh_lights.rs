//! Emitting meshes as lights: a Lambertian point under an emitting square against its
//! form factor, textured emission, the OBJ Cornell box lit by its own lamp against the
//! analytic irradiance, the default-lights rule, both backends and thread counts,
//! scene-file syntax and errors.

use std::f64::consts::PI;

use glam::{Vec2, Vec3};
use snell::accel::Backend;
use snell::color::Rgb;
use snell::scene::{Scene, Surface};
use snell::shading::material::Material;
use snell::shading::texture::{Pattern, Procedural, TexSpace, TextureRef};

use crate::render::{add, assert_close, base, center, emitter, lambert, mesh, ortho, render, render_on, square};
use crate::util::{assets, load, toml_error};

const RHO: f32 = 0.5;

/// E/L at a point at height h below the corner of an a×b rectangle parallel to its
/// surface (π times the form factor; the area-light tests derive it).
fn corner(a: f64, b: f64, h: f64) -> f64 {
    let (x, y) = (a / h, b / h);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    0.5 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
}

fn lamp(l: Rgb) -> Material {
    Material { light: true, ..emitter(l) }
}

/// The plane z = 0 (ρ = 0.5) seen head-on at its origin through a tiny orthographic view
/// from just above it, 2×2 pixels of 16 samples, under an emitting square of half-size
/// `half` at height `h` made by `material`.
fn plane_under(half: f32, h: f32, material: Material) -> Scene {
    let mut s = base(ortho(Vec3::new(0.0, 0.0, 0.25 * h), -Vec3::Z, 1e-5), 2, 16);
    add(&mut s, mesh(square(Vec3::ZERO, Vec3::Z, 100.0)), lambert(RHO));
    add(&mut s, mesh(square(Vec3::new(0.0, 0.0, h), -Vec3::Z, half)), material);
    s
}

#[test]
fn emitting_square_gives_its_form_factor() {
    // 64 light samples × 16 camera samples, each set rotated its own way, uniform over
    // the solid angle of each triangle: what varies is the receiver's cos θ, 0.58 to 1
    // over the first square (1e-3; 3e-4 measured) and 0.26 to 1 over the second, 4 times
    // wider than its height (3e-3; 1.4e-3 measured, 3.6e-3 when sampled by area).
    // The third, 6 away, is sampled by area.
    for (half, h, tolerance) in [(0.5f32, 1.0f32, 1e-3), (2.0, 0.75, 3e-3), (0.25, 6.0, 1e-3)] {
        let l = Rgb::new(4.0, 2.0, 1.0);
        let mut s = plane_under(half, h, lamp(l));
        s.settings.light_samples = Some(64);
        let e_over_l = 4.0 * corner(f64::from(half), f64::from(half), f64::from(h));
        let want = l * (f64::from(RHO) / PI * e_over_l) as f32;
        let backends = Backend::available();
        let first = render_on(&s, backends[0]);
        assert_close(center(&first), want, tolerance, &format!("half {half}, h {h}"));
        assert_eq!(first.stats.shadow_rays, 64 * first.stats.camera_rays, "one shadow ray per sample");
        assert_eq!(first.stats.lights, "emitting meshes: 2 triangles of 1 mesh, 64 shadow rays per shading point");
        for &b in &backends[1..] {
            // The camera rays' hits differ by an ulp or so between backends, and the
            // light samples' directions with them: within 64 ulps.
            let other = render_on(&s, b);
            assert_close(center(&other), center(&first), 64.0 * f32::EPSILON, &format!("{b} vs {}", backends[0]));
        }
        // Without `light`, the square only glows: the plane is black.
        let glow = plane_under(half, h, emitter(l));
        assert_eq!(center(&render(&glow)), Rgb::ZERO, "emission that does not light");
    }
}

#[test]
fn textured_emission_lights_by_its_texture() {
    // A 2×2 checker on the square's UVs (black, white): two opposite quarters emit, and
    // the point under the centre receives exactly half the square's irradiance.
    let (half, h) = (0.5f32, 1.0f32);
    let checker =
        Procedural { pattern: Pattern::Checker, colors: [Rgb::ZERO, Rgb::ONE], space: TexSpace::Uv, frequency: 2.0 };
    let painted = Material {
        emission_texture: Some(TextureRef { srgb: false, ..TextureRef::procedural("checker", checker) }),
        ..lamp(Rgb::splat(3.0))
    };
    let mut s = plane_under(half, h, painted);
    s.surfaces[1] = Surface { uvs: vec![vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]], ..s.surfaces[1].clone() };
    s.settings.light_samples = Some(64);
    let e_over_l = 0.5 * 4.0 * corner(f64::from(half), f64::from(half), f64::from(h));
    let want = Rgb::splat(3.0 * (f64::from(RHO) / PI * e_over_l) as f32);
    assert_close(center(&render(&s)), want, 1e-2, "half the square emits");
    // Seen by the camera, the square shows its checker.
    let mut seen = s.clone();
    seen.camera = Some(ortho(Vec3::ZERO + Vec3::Z * 0.1, Vec3::Z, 0.5));
    (seen.settings.width, seen.settings.height, seen.settings.spp) = (4, 4, 1);
    let r = render(&seen);
    let lit = r.film.pixels().iter().filter(|p| **p == Rgb::splat(3.0)).count();
    let dark = r.film.pixels().iter().filter(|p| **p == Rgb::ZERO).count();
    assert_eq!((lit, dark), (8, 8), "{:?}", r.film.pixels());
}

/// Floor point (0.7, 0, −0.8) of McGuire's CornellBox-Original.obj: nothing lies between
/// it and the lamp, a rectangle x ∈ [−0.24, 0.23], z ∈ [−0.22, 0.16] at y = 1.98 of
/// radiance Ke = (17, 12, 4); the floor's Kd is (0.725, 0.71, 0.68).
#[test]
fn obj_cornell_box_is_lit_by_its_lamp() {
    let Some(dir) = assets("obj_cornell_box_is_lit_by_its_lamp") else { return };
    let mut s = load(&dir.join("obj/mcguire-cornell/CornellBox-Original.obj")).unwrap();
    assert!(s.lights.is_empty(), "the lamp (Ke, no map_Ke) is the scene's light: no key and fill");
    assert_eq!(snell::scene::emitters(&s).len(), 1);
    s.camera = Some(ortho(Vec3::new(0.7, 1.0, -0.8), -Vec3::Y, 1e-5));
    (s.settings.width, s.settings.height, s.settings.spp, s.settings.light_samples) = (2, 2, 16, Some(64));
    let (p, h) = ((0.7f64, -0.8f64), f64::from(1.98f32));
    let (x0, x1) = (p.0 - f64::from(0.23f32), p.0 - f64::from(-0.24f32));
    let (z0, z1) = (f64::from(-0.22f32) - p.1, f64::from(0.16f32) - p.1);
    let e_over_l = corner(x1, z1, h) - corner(x0, z1, h) - corner(x1, z0, h) + corner(x0, z0, h);
    let want = Rgb::new(17.0 * 0.725, 12.0 * 0.71, 4.0 * 0.68) * (e_over_l / PI) as f32;
    for b in Backend::available() {
        assert_close(center(&render_on(&s, *b)), want, 5e-3, &format!("{b}"));
    }
}

#[test]
fn painted_emission_keeps_the_default_lights() {
    let tmp = tempfile::tempdir().unwrap();
    // An OBJ quad whose emission is painted by a texture (map_Ke): details, not a lamp.
    image::RgbImage::from_fn(2, 1, |x, _| image::Rgb([255 * (1 - x as u8); 3]))
        .save(tmp.path().join("glow.png"))
        .unwrap();
    std::fs::write(tmp.path().join("m.mtl"), "newmtl glow\nKd 0.5 0.5 0.5\nKe 2 2 2\nmap_Ke glow.png\n").unwrap();
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl glow\nf 1/1 2/2 3/3 4/4\n";
    std::fs::write(tmp.path().join("painted.obj"), obj).unwrap();
    let s = load(&tmp.path().join("painted.obj")).unwrap();
    assert_eq!(s.lights.len(), 2, "key and fill stay");
    assert!(s.materials[0].light && s.materials[0].emission_texture.is_some());
    // The same quad with a plain Ke is a lamp.
    std::fs::write(tmp.path().join("m.mtl"), "newmtl glow\nKd 0.5 0.5 0.5\nKe 2 2 2\n").unwrap();
    assert!(load(&tmp.path().join("painted.obj")).unwrap().lights.is_empty());
}

#[test]
fn mesh_light_renders_are_the_same_bits_on_any_thread_count() {
    let mut s = plane_under(0.5, 1.0, lamp(Rgb::ONE));
    add(&mut s, mesh(square(Vec3::new(0.2, 0.1, 0.5), Vec3::Z, 0.2)), lambert(RHO));
    s.camera = Some(ortho(Vec3::new(0.0, 0.0, 0.25), -Vec3::Z, 1.0));
    (s.settings.width, s.settings.height, s.settings.spp) = (24, 24, 4);
    s.settings.threads = 1;
    let one = render(&s);
    s.settings.threads = 2;
    assert!(render(&s).film.pixels() == one.film.pixels());
    // The occluder's soft shadow: some floor pixels lie between umbra and full light.
    let floor: Vec<f32> = one.film.pixels().iter().map(|p| p.x).collect();
    let max = floor.iter().copied().fold(0.0, f32::max);
    assert!(floor.iter().any(|&v| v > 0.2 * max && v < 0.8 * max), "a penumbra");
}

#[test]
fn lights_in_scene_files_and_their_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("lamp.toml");
    let objects = "[[object]]\ntype = \"quad\"\nvertices = [[0, 2, 0], [1, 2, 0], [1, 2, 1], [0, 2, 1]]\nmaterial = \"lamp\"\n\
                   [[object]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\nsize = 10\n";
    std::fs::write(&p, format!("[material.lamp]\ntype = \"phong\"\nemission = 5\nlight = true\n{objects}")).unwrap();
    let s = load(&p).unwrap();
    assert!(s.materials.iter().any(|m| m.light && m.emission == Rgb::splat(5.0)));
    assert!(s.lights.is_empty(), "the lamp lights the scene: no default lights");
    let r = render(&Scene {
        settings: snell::scene::RenderSettings { width: 16, height: 12, spp: 1, ..s.settings.clone() },
        ..s
    });
    assert!(r.stats.shadow_rays > 0 && r.film.pixels().iter().any(|p| p.x > 0.0));
    let d = tmp.path();
    assert_eq!(
        toml_error(d, &format!("[material.lamp]\ntype = \"phong\"\nlight = true\n{objects}")),
        "s.toml:3:9: material `lamp`: light: a light needs an emission"
    );
    assert_eq!(
        toml_error(
            d,
            "[material.lamp]\ntype = \"phong\"\nemission = 1\nlight = true\n\
             [[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"lamp\"\n"
        ),
        "s.toml:9:12: sphere: material `lamp` has light = true, but only triangle meshes light; \
         a sphere light is a [[light]] of type = \"sphere\""
    );
}
