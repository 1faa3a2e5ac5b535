//! `snell bench`: both backends side by side on the same rays, in one run.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};

use snell::accel::workload::{self, Workload};
use snell::accel::{self, AccelOptions, Backend, BuildQuality};
use snell::scene::{Shape, TriangleMesh, generate, gltf};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Meshes (.glb/.gltf), or generated ones: `soup:N` (N random triangles),
    /// `sphere:L` (icosphere, 20·4^L triangles). Default: the 871k-triangle dragon.
    meshes: Vec<String>,
    /// Thread counts to measure, comma-separated (0: one per core).
    #[arg(long, value_delimiter = ',', default_value = "1,0")]
    threads: Vec<usize>,
    /// Repetitions per measurement; the median is reported.
    #[arg(long, default_value_t = 5)]
    reps: usize,
    /// Camera resolution (rays per workload = width²).
    #[arg(long, default_value_t = 1024)]
    width: usize,
    /// Embree build qualities to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "medium")]
    quality: Vec<String>,
    /// Write the records as a JSON array here.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// One measured configuration (a row of the table, a record of `--json`).
#[derive(serde::Serialize)]
struct Record {
    backend: String,
    workload: &'static str,
    threads: usize,
    triangles: usize,
    build_s: f64,
    mrays_per_s: f64,
    bytes_per_triangle: f64,
}

fn assets_dir() -> PathBuf {
    std::env::var_os("SNELL_ASSETS").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("../shared/assets"))
}

fn load_mesh(spec: &str) -> anyhow::Result<TriangleMesh> {
    if let Some(n) = spec.strip_prefix("soup:") {
        let n: usize = n.parse().with_context(|| format!("{spec}: expected soup:N"))?;
        return Ok(generate::triangle_soup(n, 2.0 / (n as f32).sqrt().max(1.0), 1));
    }
    if let Some(l) = spec.strip_prefix("sphere:") {
        let l: u32 = l.parse().with_context(|| format!("{spec}: expected sphere:LEVELS"))?;
        return Ok(generate::icosphere(glam::Vec3::ZERO, 1.0, l));
    }
    Ok(gltf::load_triangles(Path::new(spec))?)
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let meshes = if args.meshes.is_empty() {
        vec![assets_dir().join("meshes/stanford_dragon_vrip.glb").display().to_string()]
    } else {
        args.meshes.clone()
    };
    let qualities: Vec<BuildQuality> =
        args.quality.iter().map(|q| q.parse()).collect::<snell::Result<_>>().context("--quality")?;
    let mut records = Vec::new();
    for spec in &meshes {
        let t = Instant::now();
        let mesh = load_mesh(spec)?;
        let triangles = mesh.len();
        eprintln!("{spec}: {triangles} triangles, loaded in {:.2} s", t.elapsed().as_secs_f64());
        let shapes = vec![Shape::Triangles(Arc::new(mesh))];
        let mut configs: Vec<(String, AccelOptions)> = Vec::new();
        if Backend::available().contains(&Backend::Embree) {
            for &q in &qualities {
                let name = format!("embree-{}", format!("{q:?}").to_lowercase());
                let base = AccelOptions { backend: Backend::Embree, quality: q, ..Default::default() };
                configs.push((name.clone(), AccelOptions { packet_width: Some(1), ..base.clone() }));
                configs.push((format!("{name}-packets"), base));
            }
        }
        configs.push(("bvh".into(), AccelOptions { backend: Backend::Bvh, ..Default::default() }));
        // One set of rays for every backend, made with the first.
        let probe = accel::build(&shapes, &configs[0].1)?;
        let bounds = shapes_bounds(&shapes);
        let primary = workload::primary_rays(&bounds, args.width, args.width);
        let points = workload::surface_points(probe.as_ref(), &primary);
        drop(probe);
        let shadow = workload::shadow_rays(&bounds, &points);
        let incoherent = workload::incoherent_rays(&points, 7);
        for &threads in &args.threads {
            let pool = accel::thread_pool(threads)?;
            let nthreads = pool.current_num_threads();
            for (name, options) in &configs {
                let (accel, build_s) = pool.install(|| -> anyhow::Result<_> {
                    let mut times = Vec::new();
                    let mut last = None;
                    for _ in 0..args.reps.clamp(1, 3) {
                        let a = accel::build(&shapes, options)?;
                        times.push(a.info().build_seconds);
                        last = Some(a);
                    }
                    Ok((last.expect("at least one build"), median(&mut times)))
                })?;
                let info = accel.info();
                let bytes_per_triangle = info.memory_bytes as f64 / triangles.max(1) as f64;
                for kind in Workload::ALL {
                    // Packets only change camera rays; single-ray configs cover the rest.
                    if name.ends_with("-packets") && kind != Workload::Primary {
                        continue;
                    }
                    let rays = match kind {
                        Workload::Primary => &primary,
                        Workload::Shadow => &shadow,
                        Workload::Incoherent => &incoherent,
                    };
                    let mut secs: Vec<f64> = (0..args.reps.max(1))
                        .map(|_| {
                            let t = Instant::now();
                            std::hint::black_box(pool.install(|| workload::trace(accel.as_ref(), kind, rays)));
                            t.elapsed().as_secs_f64()
                        })
                        .collect();
                    let mrays_per_s = rays.len() as f64 / median(&mut secs) / 1e6;
                    records.push(Record {
                        backend: name.clone(),
                        workload: kind.name(),
                        threads: nthreads,
                        triangles,
                        build_s,
                        mrays_per_s,
                        bytes_per_triangle,
                    });
                }
            }
        }
    }
    crate::print_stdout(&table(&records))?;
    if let Some(path) = &args.json {
        write_json(path, &records)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

fn shapes_bounds(shapes: &[Shape]) -> snell::geom::Aabb {
    shapes.iter().fold(snell::geom::Aabb::EMPTY, |b, s| match s {
        Shape::Triangles(m) => b.union(m.bounds()),
        Shape::Spheres(s) => s.iter().filter(|s| s.is_valid()).fold(b, |b, s| b.union(s.bounds())),
    })
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn table(records: &[Record]) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<22} {:<11} {:>7} {:>10} {:>8} {:>9} {:>9} {:>12}",
        "backend", "workload", "threads", "triangles", "build s", "Mrays/s", "B/tri", "vs bvh"
    );
    for r in records {
        let bvh = records
            .iter()
            .find(|b| {
                b.backend == "bvh" && b.workload == r.workload && b.threads == r.threads && b.triangles == r.triangles
            })
            .map(|b| format!("{:.2}×", r.mrays_per_s / b.mrays_per_s))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "{:<22} {:<11} {:>7} {:>10} {:>8.3} {:>9.2} {:>9.1} {:>12}",
            r.backend, r.workload, r.threads, r.triangles, r.build_s, r.mrays_per_s, r.bytes_per_triangle, bvh
        );
    }
    out
}

fn write_json(path: &Path, records: &[Record]) -> anyhow::Result<()> {
    if records.is_empty() {
        bail!("no records to write");
    }
    let json = serde_json::to_string_pretty(records)?;
    std::fs::write(path, json + "\n").with_context(|| format!("{}: cannot write", path.display()))
}
