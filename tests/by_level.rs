//! Pixels traced level by level, their shadow rays answered at the end (the default in
//! RGB), give the bits of camera samples traced depth first with every shadow ray
//! answered at once: on both backends, over scenes that exercise each kind of record
//! (emitters seen, the environment, area and mesh lights, deep glass trees, textures).

use std::path::Path;

use snell::accel::{AccelOptions, Backend};
use snell::integrator::{self, RenderOptions};
use snell::scene::Scene;

fn scene_file(name: &str) -> Scene {
    crate::util::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

fn sized(mut s: Scene, (width, height, spp): (u32, u32, u32)) -> Scene {
    (s.settings.width, s.settings.height, s.settings.spp) = (width, height, spp);
    s
}

/// `s` rendered on `backend` level by level (`by_level`) or depth first.
fn render(s: &Scene, backend: Backend, by_level: bool) -> integrator::Render {
    let options = AccelOptions { backend, ..integrator::accel_options(&s.settings) };
    let accel = snell::accel::build(&s.shapes, &options).unwrap();
    integrator::render_with(s, accel.as_ref(), &RenderOptions { by_level, ..RenderOptions::default() }).unwrap()
}

/// Both ways on every backend: the same pixels and rays, and every pixel (or none,
/// where `expect_levels` is false) traced level by level.
fn same_bits(name: &str, s: &Scene, expect_levels: bool) {
    for &backend in Backend::available() {
        let (levels, depth) = (render(s, backend, true), render(s, backend, false));
        assert!(levels.film.pixels() == depth.film.pixels(), "{name} on {backend}: the images differ");
        let (a, b) = (&levels.stats, &depth.stats);
        assert_eq!(a.total_rays(), b.total_rays(), "{name} on {backend}");
        assert_eq!(
            (a.shadow_rays, a.reflection_rays, a.refraction_rays, a.cut_branches, a.depth_limited, a.tir_events),
            (b.shadow_rays, b.reflection_rays, b.refraction_rays, b.cut_branches, b.depth_limited, b.tir_events),
            "{name} on {backend}"
        );
        let pixels = u64::from(s.settings.width) * u64::from(s.settings.height);
        assert_eq!(a.pixels_by_level, if expect_levels { pixels } else { 0 }, "{name} on {backend}");
        assert!(!expect_levels || a.wavelengths == 0, "{name} on {backend}: RGB transport");
        assert_eq!(b.pixels_by_level, 0, "{name} on {backend}");
    }
}

#[test]
fn level_by_level_gives_the_bits_of_depth_first() {
    let mut area = sized(snell::scene::builtin::showcase_area(), (40, 30, 4));
    area.settings.light_samples = Some(16);
    let scenes = [
        ("showcase", sized(snell::scene::builtin::showcase(), (40, 30, 16))),
        ("showcase-area", area),
        // A mesh light seen by the camera and lighting the box; a mirror and glass.
        ("cornell-box", sized(scene_file("cornell-box.toml"), (32, 32, 4))),
        // Glass ten levels deep, total internal reflection, two point lights.
        ("lecture-spheres", sized(scene_file("lecture-spheres.toml"), (40, 40, 16))),
        // The environment seen past the geometry.
        ("window-sky", sized(scene_file("window-sky.toml"), (32, 24, 4))),
        ("textures", sized(scene_file("textures.toml"), (32, 24, 4))),
        ("conductors", sized(scene_file("conductors.toml"), (32, 24, 4))),
        ("glass-sphere-two-lights", sized(scene_file("glass-sphere-two-lights.toml"), (32, 24, 9))),
    ];
    for (name, s) in &scenes {
        same_bits(name, s, true);
    }
}

#[test]
fn level_by_level_gives_the_bits_of_depth_first_on_the_glass_dragon() {
    if crate::util::assets("level_by_level_gives_the_bits_of_depth_first_on_the_glass_dragon").is_none() {
        return;
    }
    let s = sized(scene_file("glass-dragon.toml"), (24, 24, 4));
    same_bits("glass-dragon", &s, true);
}

#[test]
fn transmissive_shadows_and_spectral_transport_stay_depth_first() {
    let mut glass = sized(scene_file("lecture-spheres.toml"), (16, 16, 4));
    glass.settings.transmissive_shadows = true;
    same_bits("lecture-spheres, transmissive shadows", &glass, false);
    // A dispersive prism: spectral transport.
    let prism = sized(scene_file("prism.toml"), (16, 12, 4));
    same_bits("prism", &prism, false);
    assert!(render(&prism, Backend::Bvh, true).stats.wavelengths > 0, "the prism renders spectrally");
}

#[test]
fn mesh_bytes_count_indices_positions_and_normals() {
    // The lecture's checkerboard: 400 quads of 4 corners and 2 triangles, no normals;
    // its spheres hold no mesh.
    let spheres = scene_file("lecture-spheres.toml");
    assert_eq!(spheres.mesh_bytes(), 400 * 2 * 12 + 400 * 4 * 12);
    // One triangle with shading normals: its indices and three positions and normals.
    let mut one = spheres.clone();
    let mesh = snell::geom::TriangleMesh::new(vec![glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z], vec![[0, 1, 2]]);
    one.shapes = vec![snell::geom::Shape::Triangles(std::sync::Arc::new(mesh))];
    one.surfaces =
        vec![snell::scene::Surface { normals: Some(vec![glam::Vec3::Z; 3]), ..snell::scene::Surface::default() }];
    assert_eq!(one.mesh_bytes(), 12 + 3 * 12 + 3 * 12);
}
