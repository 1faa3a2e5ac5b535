//! What camera-relative rendering costs (`snell::scene::rebase`): deciding whether to
//! rebase (one pass over the positions) and rebasing (one f64 addition per vertex, here
//! with the copy of the mesh that a scene sharing it makes, as `integrator::render`
//! does for a caller's scene), against the accelerator build of the same mesh, which
//! every render pays anyway.
//!
//! `cargo bench --bench rebase`: a 300k-triangle soup (900k vertices) placed 10⁴ from
//! the origin, its camera beside it.

use std::sync::Arc;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use glam::{DVec3, Vec3};
use snell::accel::{self, AccelOptions};
use snell::geom::Shape;
use snell::geom::shape::generate;
use snell::scene::builtin::baked;
use snell::scene::{Camera, Scene, Surface};

fn far_soup() -> Scene {
    let mesh = generate::triangle_soup(300_000, 2.0 / (300_000f32).sqrt(), 1);
    let scene = Scene {
        shapes: vec![Shape::Triangles(Arc::new(mesh))],
        surfaces: vec![Surface::default()],
        camera: Some(Camera::look_at(Vec3::new(0.0, 0.5, 3.0), Vec3::ZERO, Vec3::Y, 50.0)),
        ..Scene::default()
    };
    baked(scene, DVec3::splat(1e4))
}

fn rebase(c: &mut Criterion) {
    let scene = far_soup();
    let mut g = c.benchmark_group("rebase 300k triangles");
    g.sample_size(10);
    g.bench_function("decide (auto)", |b| b.iter(|| scene.camera_relative_target()));
    g.bench_function("rebase on the camera (copying the shared mesh)", |b| {
        b.iter_batched(|| scene.clone(), |mut s| s.camera_relative(), BatchSize::LargeInput)
    });
    g.bench_function("build (BVH, for scale)", |b| {
        let options = AccelOptions { backend: accel::Backend::Bvh, ..AccelOptions::default() };
        b.iter(|| accel::build(&scene.shapes, &options).expect("build"))
    });
    g.finish();
}

criterion_group!(benches, rebase);
criterion_main!(benches);
