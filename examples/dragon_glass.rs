//! The 871k-triangle Stanford dragon in glass on a checkerboard, two point lights,
//! 512×512 at 16 spp, rendered with every backend of the build (and, for Embree, with
//! and without camera-ray packets) in one run; prints build time, render time and
//! Mrays/s for each, and writes `dragon_glass.png` from the first. Then times camera
//! rays alone with and without Embree packets.
//!
//!     $ SNELL_ASSETS=../shared/assets cargo run --release --example dragon_glass [-- OUT.png]

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use snell::accel::{self, AccelOptions, Backend};
use snell::integrator::{self, RenderOptions};
use snell::scene::material::{Dielectric, Phong};
use snell::scene::{Camera, Light, Material, Model, Rgb, Scene, Shape, Sphere, Surface, gltf, showcase};

fn main() -> anyhow::Result<()> {
    let assets = std::env::var_os("SNELL_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets"));
    let out = std::env::args_os().nth(1).map_or_else(|| PathBuf::from("dragon_glass.png"), PathBuf::from);
    let start = Instant::now();
    let dragon = gltf::load_triangles(&assets.join("meshes/stanford_dragon_vrip.glb"))?;
    println!("loaded {} triangles in {:.2} s", dragon.len(), start.elapsed().as_secs_f64());
    let scene = dragon_scene(dragon);
    for &backend in Backend::available() {
        let options = AccelOptions { backend, ..integrator::accel_options(&scene.settings) };
        let start = Instant::now();
        let accel = accel::build(&scene.shapes, &options)?;
        let build = start.elapsed().as_secs_f64();
        let packet_modes: &[bool] = if backend == Backend::Embree { &[true, false] } else { &[true] };
        for &packets in packet_modes {
            let r = integrator::render_with(
                &scene,
                accel.as_ref(),
                &RenderOptions { camera_packets: packets, ..RenderOptions::default() },
            )?;
            println!(
                "{backend:>6} packets {:<3}: build {build:.2} s, render {:.2} s, {:.2}M rays, {:.2} Mrays/s",
                if packets { "on" } else { "off" },
                r.stats.render_seconds,
                r.stats.total_rays() as f64 / 1e6,
                r.stats.mrays_per_second()
            );
            if backend == Backend::available()[0] && packets {
                println!("{}", r.stats);
                r.film.write(&out)?;
            }
        }
    }
    println!("wrote {}", out.display());
    camera_packets(&scene)
}

/// Camera rays only (no lights, `max_depth` 0), packets on and off alternating, three
/// times each: the medians, so that a busy machine does not decide the comparison.
fn camera_packets(scene: &Scene) -> anyhow::Result<()> {
    if !Backend::available().contains(&Backend::Embree) {
        return Ok(());
    }
    let mut s = scene.clone();
    s.lights.clear();
    s.settings.max_depth = 0;
    let accel = accel::build(&s.shapes, &AccelOptions { backend: Backend::Embree, ..AccelOptions::default() })?;
    let mut times = [Vec::new(), Vec::new()];
    for _ in 0..3 {
        for (i, packets) in [true, false].into_iter().enumerate() {
            let options = RenderOptions { camera_packets: packets, ..RenderOptions::default() };
            times[i].push(integrator::render_with(&s, accel.as_ref(), &options)?.stats.render_seconds);
        }
    }
    let rays = f64::from(s.settings.width * s.settings.height * s.settings.spp) / 1e6;
    for (i, name) in ["on", "off"].iter().enumerate() {
        times[i].sort_by(f64::total_cmp);
        let t = times[i][1];
        println!("embree camera rays only, packets {name:<3}: {t:.3} s, {:.2} Mrays/s (median of 3)", rays / t);
    }
    Ok(())
}

/// The dragon (clear glass, n = 1.5) standing on a checkerboard scaled to it.
fn dragon_scene(dragon: snell::scene::TriangleMesh) -> Scene {
    let b = dragon.bounds();
    let (center, size) = (b.center(), b.extent().max_element());
    let mut s = Scene::default();
    let mut add = |shape: Shape, material: Material| {
        s.surfaces.push(Surface { material: s.materials.len() as u32, ..Surface::default() });
        s.materials.push(material);
        s.shapes.push(shape);
    };
    add(
        Shape::Triangles(Arc::new(dragon)),
        Material { model: Model::Dielectric(Dielectric::default()), ..Material::default() },
    );
    let square = size / 4.0;
    let (mut light, mut dark) = showcase::checker_floor(24, square);
    for p in light.positions.iter_mut().chain(dark.positions.iter_mut()) {
        *p += Vec3::new(center.x, b.min.y, center.z);
    }
    let phong = |rho: f32| Material {
        model: Model::Phong(Phong { diffuse: Rgb::splat(rho), ..Phong::default() }),
        ..Material::default()
    };
    add(Shape::Triangles(Arc::new(light)), phong(0.75));
    add(Shape::Triangles(Arc::new(dark)), phong(0.08));
    // A faint sky around everything, for the glass to refract and reflect.
    add(
        Shape::Spheres(Arc::new(vec![Sphere { center, radius: 20.0 * size }])),
        Material {
            model: Model::Phong(Phong { diffuse: Rgb::ZERO, ..Phong::default() }),
            emission: Rgb::new(0.12, 0.17, 0.3),
            ..Material::default()
        },
    );
    let d = 2.0 * size;
    let e = 1.2; // irradiance (W/m²) at the dragon from the key light
    s.lights = vec![
        Light::Point {
            position: center + d * Vec3::new(-0.6, 0.9, 0.7),
            intensity: Rgb::splat(e * d * d),
            range: None,
        },
        Light::Point {
            position: center + d * Vec3::new(0.8, 0.5, 0.4),
            intensity: Rgb::splat(0.3 * e * d * d),
            range: None,
        },
    ];
    let eye = center + size * Vec3::new(0.35, 0.45, 1.25);
    s.camera = Some(Camera::look_at(eye, center - Vec3::new(0.0, 0.1 * size, 0.0), Vec3::Y, 45.0));
    (s.settings.width, s.settings.height, s.settings.spp) = (512, 512, 16);
    s
}
