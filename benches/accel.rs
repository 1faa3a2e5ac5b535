//! Traversal and intersection kernels: Embree against our BVH, closest hit and
//! occlusion, on a seeded triangle soup with seeded rays (`snell::accel::workload`),
//! and each backend's build of the same soup.
//!
//! `cargo bench --bench accel`. For whole-scene numbers on real meshes use `snell bench`.
//!
//! `SNELL_BENCH_MESH=model.glb cargo bench --bench accel` instead measures Embree
//! (medium, robust, single rays) and our BVH with each kernel it can run on that mesh,
//! on one thread (`SNELL_BENCH_THREADS` for more), interleaved round by round so that a shared machine's load falls on
//! all alike, and prints each one's median Mrays/s and its median ratio to Embree
//! over the rounds. `SNELL_BENCH_ROUNDS` and `SNELL_BENCH_WIDTH` (camera rays per
//! side) size the run; `SNELL_BENCH_BVH_BINS`, `_LEAF` and `_TRAVERSAL_COST` set the
//! BVH's build options; `SNELL_BENCH_BVH_SWEEP=8:1,16:2` adds trees of those
//! leaf sizes and traversal costs; `SNELL_BENCH_BVH_SPATIAL=1e-4:0.3:16` adds trees with
//! spatial splits of those `α`, duplication budgets and spatial bins;
//! `SNELL_BENCH_BVH_4K=1` adds the default tree on ordinary 4 KiB pages.
//! `SNELL_BENCH_BACKENDS=bvh-avx2,...` and `SNELL_BENCH_WORKLOADS=incoherent,...`
//! keep only the named backends and workloads, to profile one of them.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use criterion::{Criterion, criterion_group};
use snell::accel::bvh::{Bvh, BvhOptions, Kernel, SpatialSplits};
use snell::accel::workload::Workload;
use snell::accel::{self, Accel, AccelOptions, Backend, workload};
use snell::geom::shape::generate;
use snell::geom::{Ray, Shape};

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
/// A backend under comparison: its name and the structure.
type Named = (String, Box<dyn Accel>);

/// The environment variable `name` parsed, or `default`.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|r| r.parse().ok()).unwrap_or(default)
}

/// The interleaved comparison on a real mesh (see the module docs).
fn interleaved(path: &std::path::Path) {
    let rounds: usize = env_or("SNELL_BENCH_ROUNDS", 11);
    let width: usize = env_or("SNELL_BENCH_WIDTH", 384);
    let threads: usize = env_or("SNELL_BENCH_THREADS", 1);
    let mesh = snell::scene::load::gltf::load_triangles(path).expect("load the mesh").0;
    let shapes = vec![Shape::Triangles(Arc::new(mesh))];
    let bounds = shapes[0].bounds();
    let options = bvh_options();
    let bvh = Bvh::build(&shapes, &options);
    let backends = backends(&shapes, &options, &bvh);
    for (name, accel) in &backends {
        let info = accel.info();
        println!(
            "{name:<22} build {:>6.3} s, {:.1} B/tri",
            info.build_seconds,
            info.memory_bytes as f64 / info.primitives as f64
        );
    }
    let camera = workload::primary_rays(&bounds, width, width);
    let points = workload::surface_points(backends[0].1.as_ref(), &camera);
    let mut workloads = vec![
        (Workload::Primary, camera.clone()),
        (Workload::Shadow, workload::shadow_rays(&bounds, &points)),
        (Workload::Incoherent, workload::incoherent_rays(&points, 7)),
    ];
    // Only the named workloads: `primary,shadow,incoherent` or part of it.
    if let Ok(keep) = std::env::var("SNELL_BENCH_WORKLOADS") {
        workloads.retain(|(kind, _)| keep.split(',').any(|k| k == kind.name()));
    }
    let rates = measure(&backends, &workloads, rounds, threads);
    println!(
        "{} triangles, {rounds} rounds, {threads} thread(s), {options:?}, {:.1} B/tri",
        bvh.primitives(),
        bvh.memory_bytes() as f64 / bvh.primitives() as f64
    );
    report(&backends, &workloads, &rates);
}

/// The BVH's build options, from `SNELL_BENCH_BVH_BINS`, `_LEAF` and `_TRAVERSAL_COST`.
fn bvh_options() -> BvhOptions {
    let env = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<f32>().ok());
    let defaults = BvhOptions::default();
    BvhOptions {
        bins: env("SNELL_BENCH_BVH_BINS").map_or(defaults.bins, |b| b as usize),
        max_leaf_size: env("SNELL_BENCH_BVH_LEAF").map_or(defaults.max_leaf_size, |l| l as usize),
        traversal_cost: env("SNELL_BENCH_BVH_TRAVERSAL_COST").unwrap_or(defaults.traversal_cost),
        ..defaults.clone()
    }
}

/// The backends to compare, Embree first when there is one: our `bvh` with each kernel
/// the CPU runs, and the variants the environment asks for (see the module docs),
/// only the ones `SNELL_BENCH_BACKENDS` names if it is set.
fn backends(shapes: &[Shape], options: &BvhOptions, bvh: &Bvh) -> Vec<Named> {
    let mut backends: Vec<Named> = Vec::new();
    if Backend::available().contains(&Backend::Embree) {
        let options = AccelOptions { backend: Backend::Embree, packet_width: Some(1), ..AccelOptions::default() };
        backends.push(("embree-medium-robust".into(), accel::build(shapes, &options).expect("build")));
    }
    for kernel in [Kernel::Portable, Kernel::Avx2] {
        let mut b = bvh.clone();
        if b.set_kernel(kernel) {
            backends.push((format!("bvh-{kernel:?}").to_lowercase(), Box::new(b)));
        }
    }
    // The default tree on ordinary 4 KiB pages instead of huge ones.
    if std::env::var_os("SNELL_BENCH_BVH_4K").is_some() {
        let mut b = bvh.clone();
        b.set_huge_pages(false);
        backends.push(("bvh-4k-pages".into(), Box::new(b)));
    }
    backends.extend(swept_trees(shapes, options));
    backends.extend(spatial_trees(shapes, options));
    // Only the named backends, for profiling one at a time: `NAME,...`.
    if let Ok(keep) = std::env::var("SNELL_BENCH_BACKENDS") {
        backends.retain(|(name, _)| keep.split(',').any(|k| k == name));
        assert!(!backends.is_empty(), "SNELL_BENCH_BACKENDS={keep} names none of the backends");
    }
    backends
}

/// More build options to compare, with the default kernel: `SNELL_BENCH_BVH_SWEEP=LEAF:COST,...`.
fn swept_trees(shapes: &[Shape], options: &BvhOptions) -> Vec<Named> {
    let sweep = std::env::var("SNELL_BENCH_BVH_SWEEP").unwrap_or_default();
    let mut out: Vec<Named> = Vec::new();
    for spec in sweep.split(',').filter(|s| !s.is_empty()) {
        let (leaf, cost) = spec.split_once(':').expect("LEAF:COST");
        let o = BvhOptions {
            max_leaf_size: leaf.parse().expect("leaf size"),
            traversal_cost: cost.parse().expect("traversal cost"),
            ..options.clone()
        };
        let b = Bvh::build(shapes, &o);
        let bytes = b.memory_bytes() as f64 / b.primitives() as f64;
        out.push((format!("bvh-{leaf}:{cost}-{bytes:.0}B"), Box::new(b)));
    }
    out
}

/// Trees with spatial splits to compare, with the default kernel:
/// `SNELL_BENCH_BVH_SPATIAL=ALPHA:DUPLICATION:BINS,...`.
fn spatial_trees(shapes: &[Shape], options: &BvhOptions) -> Vec<Named> {
    let spatial = std::env::var("SNELL_BENCH_BVH_SPATIAL").unwrap_or_default();
    let mut out: Vec<Named> = Vec::new();
    for spec in spatial.split(',').filter(|s| !s.is_empty()) {
        let mut parts = spec.split(':');
        let mut next = |what: &str| parts.next().unwrap_or_else(|| panic!("{what} in ALPHA:DUPLICATION:BINS"));
        let (alpha, dup, bins) = (next("alpha"), next("duplication"), next("bins"));
        let split = SpatialSplits {
            alpha: alpha.parse().expect("alpha"),
            duplication: dup.parse().expect("duplication"),
            bins: bins.parse().expect("bins"),
        };
        let b = Bvh::build_spatial(shapes, options, &split);
        let bytes = b.memory_bytes() as f64 / b.primitives() as f64;
        out.push((format!("sbvh-{alpha}:{dup}:{bins}-{bytes:.0}B"), Box::new(b)));
    }
    out
}

/// Mrays/s per workload, backend and round, on `threads` threads: every backend
/// traces every workload once per round, so that a shared machine's load falls on
/// all alike.
fn measure(
    backends: &[Named],
    workloads: &[(Workload, Vec<Ray>)],
    rounds: usize,
    threads: usize,
) -> Vec<Vec<Vec<f64>>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    // rates[workload][backend][round]
    let mut rates = vec![vec![Vec::with_capacity(rounds); backends.len()]; workloads.len()];
    for _ in 0..rounds {
        for (w, (kind, rays)) in workloads.iter().enumerate() {
            for (b, (_, accel)) in backends.iter().enumerate() {
                let start = Instant::now();
                black_box(pool.install(|| workload::trace(accel.as_ref(), *kind, rays)));
                rates[w][b].push(rays.len() as f64 / start.elapsed().as_secs_f64() / 1e6);
            }
        }
    }
    rates
}

/// Each backend's median rate per workload, and its median ratio to the first backend
/// over the rounds.
fn report(backends: &[Named], workloads: &[(Workload, Vec<Ray>)], rates: &[Vec<Vec<f64>>]) {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!("{:<22} {:<11} {:>8} {:>9}", "backend", "workload", "Mrays/s", "vs first");
    for (w, (kind, _)) in workloads.iter().enumerate() {
        for (b, (name, _)) in backends.iter().enumerate() {
            let rounds = rates[w][b].len();
            let ratio = median((0..rounds).map(|r| rates[w][b][r] / rates[w][0][r]).collect());
            println!("{name:<22} {:<11} {:>8.2} {ratio:>8.2}×", kind.name(), median(rates[w][b].clone()));
        }
    }
}

fn main() {
    if let Some(mesh) = std::env::var_os("SNELL_BENCH_MESH") {
        interleaved(std::path::Path::new(&mesh));
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
