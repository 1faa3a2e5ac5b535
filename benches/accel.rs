//! Traversal and intersection kernels: Embree against our BVH, closest hit and
//! occlusion, on a seeded triangle soup with seeded rays (`snell::accel::workload`),
//! and each backend's build of the same soup.
//!
//! `cargo bench --bench accel`. For whole-scene numbers on real meshes use `snell bench`.

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use snell::accel::{self, AccelOptions, Backend, workload};
use snell::scene::{Shape, generate};

fn kernels(c: &mut Criterion) {
    let mesh = generate::triangle_soup(100_000, 2.0 / (100_000f32).sqrt(), 1);
    let shapes = vec![Shape::Triangles(Arc::new(mesh))];
    let bounds = shapes[0].bounds();
    let camera = workload::primary_rays(&bounds, 64, 64);
    for &backend in Backend::available() {
        let options = AccelOptions { backend, packet_width: Some(1), ..AccelOptions::default() };
        let accel = accel::build(&shapes, &options).expect("build");
        let points = workload::surface_points(accel.as_ref(), &camera);
        let shadow = workload::shadow_rays(&bounds, &points);
        let incoherent = workload::incoherent_rays(&points, 7);
        let mut group = c.benchmark_group(format!("accel/{backend}"));
        group.bench_function("build", |b| b.iter(|| accel::build(black_box(&shapes), &options).expect("build")));
        group.bench_function("closest_hit_primary", |b| {
            b.iter(|| camera.iter().filter(|r| accel.intersect(black_box(r)).is_some()).count())
        });
        group.bench_function("closest_hit_incoherent", |b| {
            b.iter(|| incoherent.iter().filter(|r| accel.intersect(black_box(r)).is_some()).count())
        });
        group.bench_function("occlusion_shadow", |b| {
            b.iter(|| shadow.iter().filter(|r| accel.occluded(black_box(r))).count())
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2));
    targets = kernels
}
criterion_main!(benches);
