//! Exact dielectric Fresnel against Schlick's approximation, over seeded cosines and
//! both directions of a glass interface. `cargo bench --bench shading`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use snell::geom::SplitMix64;
use snell::shading::fresnel::{fresnel_dielectric, fresnel_schlick};

fn fresnel(c: &mut Criterion) {
    let mut rng = SplitMix64(3);
    let inputs: Vec<(f32, f32)> =
        (0..4096).map(|i| (rng.next_f32(), if i % 2 == 0 { 1.5 } else { 1.0 / 1.5 })).collect();
    let mut group = c.benchmark_group("fresnel");
    group.bench_function("exact", |b| {
        b.iter(|| inputs.iter().map(|&(cos, eta)| fresnel_dielectric(black_box(cos), black_box(eta))).sum::<f32>())
    });
    group.bench_function("schlick", |b| {
        b.iter(|| inputs.iter().map(|&(cos, eta)| fresnel_schlick(black_box(cos), black_box(eta))).sum::<f32>())
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2));
    targets = fresnel
}
criterion_main!(benches);
