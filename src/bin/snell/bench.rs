//! `snell bench`: both backends side by side on the same rays, in one run.
//!
//! Configurations: Embree at each build quality (low, medium, high), with and without
//! `RTC_SCENE_FLAG_ROBUST`, single rays (and packets for camera rays and batched shadow rays, robust
//! only); our BVH with single rays (`bvh`) and with packets for camera rays
//! (`bvh-packets`). Workloads (all unless `--workloads` names some): `primary`
//! (camera rays), `shadow` (toward a point light), `incoherent` (random directions from the camera hits), `secondary` (the
//! reflected and refracted rays of a glass render at the camera hits, η = 1.5: one
//! reflection and, unless totally reflected, one refraction per hit), and
//! `area-shadow` (`--area-samples` stratified rays from each camera hit toward a quad
//! light, one `occluded` call per ray) with `area-shadow-batch` (the same rays, each
//! hit's as one `occluded_batch`: Embree's occlusion packets in the `-packets`
//! configurations, `--packet-width` choosing their widths). Times are the
//! median of `--reps` runs, taken round robin (each repetition runs every backend
//! and workload once, all backends built beforehand and held at once), as wall-clock rates and as rates per CPU second of the
//! process (steadier on a shared machine); memory is the structure's own bytes per
//! input triangle. `--bvh-bins`, `--bvh-leaf` and `--bvh-traversal-cost` set the
//! BVH's build options.
//!
//! Embree's build runs on its own TBB pool, which uses every core whatever `--threads`
//! says: build times are all-core for Embree, pool-sized for the BVH. Traversal runs
//! on the rayon pool of `--threads` threads for both.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};

use snell::accel::bvh::BvhOptions;
use snell::accel::workload::{self, Workload};
use snell::accel::{self, Accel, AccelOptions, Backend, BuildQuality};
use snell::geom::shape::generate;
use snell::geom::{Ray, Shape, TriangleMesh};
use snell::scene::load::gltf;
use snell::shading::{reflect, refract};

use crate::bench_raw::{self, Structure};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Meshes (.glb/.gltf/.obj), or generated ones: `soup:N` (N random triangles),
    /// `sphere:L` (icosphere, 20·4^L triangles; `sphere:9` is 5.2M, `soup:10000000`
    /// 10M). Default: the 871k-triangle dragon and its 202k-triangle version.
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
    /// Workloads to measure, comma-separated (default: all of them: primary, shadow,
    /// incoherent, secondary, area-shadow, area-shadow-batch).
    #[arg(long, value_delimiter = ',', value_parser = parse_kind)]
    workloads: Vec<Kind>,
    /// Embree build qualities to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "low,medium,high")]
    quality: Vec<String>,
    /// Embree's robust flag settings to measure, comma-separated (`true`, `false`).
    #[arg(long, value_delimiter = ',', default_value = "true,false")]
    robust: Vec<bool>,
    /// Our BVH's SAH bins per axis.
    #[arg(long, default_value_t = BvhOptions::default().bins)]
    bvh_bins: usize,
    /// Our BVH's largest leaf, in primitives.
    #[arg(long, default_value_t = BvhOptions::default().max_leaf_size)]
    bvh_leaf: usize,
    /// Our BVH's SAH cost of a node visit, in block tests.
    #[arg(long, default_value_t = BvhOptions::default().traversal_cost)]
    bvh_traversal_cost: f32,
    /// Shadow rays per camera hit toward the quad light (`area-shadow` workloads).
    #[arg(long, default_value_t = 16)]
    area_samples: usize,
    /// Embree packet widths of the `-packets` configurations, comma-separated (4, 8,
    /// 16; each becomes `-packets<W>`). Default: the widest the library runs natively.
    #[arg(long, value_delimiter = ',')]
    packet_width: Vec<usize>,
    /// Write the records as a JSON array here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Time whole renders (build + render) instead: the positional arguments are scene
    /// files or built-in scenes (`showcase`), see `bench_render.rs`.
    #[arg(long)]
    render: bool,
    /// With --render: samples per pixel over the scenes'.
    #[arg(long)]
    spp: Option<u32>,
    /// With --render: image size WxH over the scenes'.
    #[arg(long, value_parser = crate::bench_render::parse_image_size)]
    size: Option<(u32, u32)>,
    /// With --render: backends to compare, comma-separated; ratios are to the first.
    /// Default: those of this build.
    #[arg(long, value_delimiter = ',')]
    backends: Vec<Backend>,
    /// With --render: most memory the recorded ray queries may take, all backends of
    /// a scene together (MiB, or a size with a unit: `4GiB`).
    #[arg(long, default_value = "2GiB", value_parser = snell::memory::parse_size)]
    record_limit: u64,
}

/// One measured configuration (a row of the table, a record of `--json`).
#[derive(serde::Serialize)]
pub(crate) struct Record {
    pub(crate) backend: String,
    pub(crate) workload: &'static str,
    pub(crate) threads: usize,
    pub(crate) triangles: usize,
    build_s: f64,
    pub(crate) mrays_per_s: f64,
    /// Rays per CPU second of the whole process (all threads), in millions: steadier
    /// than wall-clock rates on a shared machine.
    pub(crate) mrays_per_cpu_s: f64,
    bytes_per_triangle: f64,
    /// Rays traced per repetition.
    rays: usize,
    /// This configuration's Mrays/s over the BVH's on the same workload, mesh and
    /// threads: `bvh-packets`' for Embree's packets where it ran, else `bvh`'s (see
    /// [`fill_ratios`]).
    vs_bvh: Option<f64>,
    /// The same ratio per CPU second.
    vs_bvh_cpu: Option<f64>,
    /// This configuration's Mrays/s over its raw Embree loop's (`bench_raw`).
    pub(crate) vs_raw: Option<f64>,
    /// The same ratio per CPU second.
    pub(crate) vs_raw_cpu: Option<f64>,
}

/// The workloads, with the secondary rays `workload.rs` does not have.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Base(Workload),
    /// Reflection and refraction rays at the camera hits (intersected one by one).
    Secondary,
    /// Shadow rays toward a quad light, per ray (`false`) or per camera hit (`true`).
    AreaShadow {
        batch: bool,
    },
}

impl Kind {
    const ALL: [Kind; 6] = [
        Kind::Base(Workload::Primary),
        Kind::Base(Workload::Shadow),
        Kind::Base(Workload::Incoherent),
        Kind::Secondary,
        Kind::AreaShadow { batch: false },
        Kind::AreaShadow { batch: true },
    ];

    pub(crate) fn name(self) -> &'static str {
        match self {
            Kind::Base(w) => w.name(),
            Kind::Secondary => "secondary",
            Kind::AreaShadow { batch: false } => "area-shadow",
            Kind::AreaShadow { batch: true } => "area-shadow-batch",
        }
    }

    /// What a packet configuration changes: camera rays and batched shadow rays.
    fn uses_packets(self) -> bool {
        matches!(self, Kind::Base(Workload::Primary) | Kind::AreaShadow { batch: true })
    }
}

/// A `--workloads` name.
fn parse_kind(name: &str) -> Result<Kind, String> {
    Kind::ALL.into_iter().find(|k| k.name() == name).ok_or_else(|| {
        let names: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
        format!("unknown workload `{name}` (expected one of {})", names.join(", "))
    })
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
    let path = Path::new(spec);
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
        // Every triangle of the model, merged into one mesh.
        let scene = crate::load(path, &Default::default())?;
        let mut mesh = TriangleMesh::default();
        for shape in &scene.shapes {
            if let Shape::Triangles(m) = shape {
                let base = mesh.positions.len() as u32;
                mesh.positions.extend_from_slice(&m.positions);
                mesh.indices.extend(m.indices.iter().map(|t| t.map(|i| i + base)));
            }
        }
        return Ok(mesh);
    }
    let (mesh, warnings) = gltf::load_triangles(path)?;
    crate::warn(&warnings);
    Ok(mesh)
}

/// The first-bounce secondary rays of a glass render: at each camera hit, the mirror
/// ray and (unless totally reflected) the ray refracted into glass of index 1.5.
fn secondary_rays(accel: &dyn Accel, camera: &[Ray]) -> Vec<Ray> {
    let mut rays = Vec::with_capacity(2 * camera.len());
    for r in camera {
        let Some(h) = accel.intersect(r) else { continue };
        let d = r.d.normalize();
        let n = if h.ng.dot(d) > 0.0 { -h.ng } else { h.ng };
        let p = r.at(h.t);
        rays.push(Ray::new(workload::offset_origin(p, n), reflect(d, n)));
        if let Some(t) = refract(d, n, 1.5) {
            rays.push(Ray::new(workload::offset_origin(p, -n), t));
        }
    }
    rays
}

fn trace(structure: &Structure, kind: Kind, rays: &Rays) -> usize {
    let accel = match structure {
        Structure::Wrapped(accel) => accel.as_ref(),
        Structure::Raw(scene) => return bench_raw::trace(scene, kind, rays.raw.as_ref().expect("raw rays")),
    };
    match kind {
        Kind::Base(w) => workload::trace(accel, w, rays.of(kind)),
        Kind::Secondary => workload::trace(accel, Workload::Incoherent, rays.of(kind)),
        Kind::AreaShadow { batch } => workload::trace_area_shadow(accel, &rays.area, batch),
    }
}

/// The configuration of our BVH with packets for camera rays (`bvh` has single rays).
const BVH_PACKETS: &str = "bvh-packets";

fn configs(
    qualities: &[BuildQuality],
    robust: &[bool],
    widths: &[usize],
    bvh: &BvhOptions,
) -> Vec<(String, AccelOptions)> {
    let mut configs = Vec::new();
    if Backend::available().contains(&Backend::Embree) {
        for &q in qualities {
            for &rb in robust {
                let name = format!("embree-{q}{}", if rb { "-robust" } else { "" });
                let base = AccelOptions { backend: Backend::Embree, quality: q, robust: rb, ..Default::default() };
                configs.push((name.clone(), AccelOptions { packet_width: Some(1), ..base.clone() }));
                if rb && widths.is_empty() {
                    configs.push((format!("{name}-packets"), base));
                } else if rb {
                    for &w in widths {
                        let options = AccelOptions { packet_width: Some(w), ..base.clone() };
                        configs.push((format!("{name}-packets{w}"), options));
                    }
                }
            }
        }
    }
    configs.extend(bench_raw::configs(qualities, robust));
    let ours = AccelOptions { backend: Backend::Bvh, bvh: bvh.clone(), ..Default::default() };
    configs.push(("bvh".into(), AccelOptions { packet_width: Some(1), ..ours.clone() }));
    configs.push((BVH_PACKETS.into(), AccelOptions { packet_width: Some(snell::accel::bvh::PACKET), ..ours }));
    if qualities.contains(&BuildQuality::High) {
        // Spatial splits, the BVH's counterpart of Embree's high quality.
        let options =
            AccelOptions { backend: Backend::Bvh, quality: BuildQuality::High, bvh: bvh.clone(), ..Default::default() };
        let options = AccelOptions { packet_width: Some(1), ..options };
        configs.push(("bvh-spatial".into(), options));
    }
    configs
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if args.render {
        return run_render(args);
    }
    let qualities: Vec<BuildQuality> =
        args.quality.iter().map(|q| q.parse()).collect::<snell::Result<_>>().context("--quality")?;
    let bvh = BvhOptions {
        bins: args.bvh_bins,
        max_leaf_size: args.bvh_leaf,
        traversal_cost: args.bvh_traversal_cost,
        ..BvhOptions::default()
    };
    if let Some(w) = args.packet_width.iter().find(|w| ![4, 8, 16].contains(*w)) {
        bail!("--packet-width {w}: expected 4, 8 or 16");
    }
    let configs = configs(&qualities, &args.robust, &args.packet_width, &bvh);
    let kinds = if args.workloads.is_empty() { Kind::ALL.to_vec() } else { args.workloads.clone() };
    let mut records = Vec::new();
    for spec in &mesh_specs(args) {
        let t = Instant::now();
        let mesh = load_mesh(spec)?;
        let triangles = mesh.len();
        eprintln!("{spec}: {triangles} triangles, loaded in {:.2} s", t.elapsed().as_secs_f64());
        let shapes = vec![Shape::Triangles(Arc::new(mesh))];
        let with_raw = configs.iter().any(|c| bench_raw::is_raw(&c.0));
        let rays = Rays::new(&shapes, &configs[0].1, args.width, args.area_samples, with_raw)?;
        for &threads in &args.threads {
            let pool = accel::thread_pool(threads)?;
            let built = build_all(&pool, &shapes, triangles, &configs, args.reps)?;
            records.extend(measure(&pool, &built, &rays, triangles, (&kinds, args.reps)));
        }
    }
    fill_ratios(&mut records);
    bench_raw::fill_ratios(&mut records);
    print_notes();
    crate::print_stdout(&table::table(&records))?;
    if let Some(path) = &args.json {
        write_json(path, &records)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// `--render`: whole renders of the scenes given ([`crate::bench_render`]).
fn run_render(args: &BenchArgs) -> anyhow::Result<()> {
    if args.meshes.is_empty() {
        bail!("--render: name the scenes to render (files, or built-in names such as showcase)");
    }
    let bench = crate::bench_render::RenderBench {
        scenes: args.meshes.clone(),
        threads: args.threads.clone(),
        reps: args.reps,
        spp: args.spp,
        size: args.size,
        backends: if args.backends.is_empty() { Backend::available().to_vec() } else { args.backends.clone() },
        record_limit: usize::try_from(args.record_limit).unwrap_or(usize::MAX),
    };
    let records = crate::bench_render::run(&bench)?;
    if let Some(path) = &args.json {
        write_json(path, &records)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// The meshes to measure: those given, else the dragon at both resolutions.
fn mesh_specs(args: &BenchArgs) -> Vec<String> {
    if args.meshes.is_empty() {
        ["stanford_dragon_vrip.glb", "stanford_dragon_vrip_res2.obj"]
            .map(|m| assets_dir().join("meshes").join(m).display().to_string())
            .to_vec()
    } else {
        args.meshes.clone()
    }
}

/// One set of rays per workload, for every backend (made with the first).
struct Rays {
    primary: Vec<Ray>,
    shadow: Vec<Ray>,
    incoherent: Vec<Ray>,
    secondary: Vec<Ray>,
    area: workload::AreaShadow,
    /// The rays again as the raw Embree loops take them, when measured.
    raw: Option<bench_raw::RawSet>,
}

impl Rays {
    fn new(
        shapes: &[Shape],
        options: &AccelOptions,
        width: usize,
        area_samples: usize,
        with_raw: bool,
    ) -> anyhow::Result<Rays> {
        let probe = accel::build(shapes, options)?;
        let bounds = shapes_bounds(shapes);
        let primary = workload::primary_rays(&bounds, width, width);
        let points = workload::surface_points(probe.as_ref(), &primary);
        let secondary = secondary_rays(probe.as_ref(), &primary);
        let shadow = workload::shadow_rays(&bounds, &points);
        let incoherent = workload::incoherent_rays(&points, 7);
        let area = workload::area_shadow_rays(&bounds, &points, area_samples, 11);
        let raw = with_raw.then(|| bench_raw::RawSet::new(&primary, &shadow, &incoherent, &secondary)).transpose()?;
        Ok(Rays { primary, shadow, incoherent, secondary, area, raw })
    }

    fn of(&self, kind: Kind) -> &[Ray] {
        match kind {
            Kind::Base(Workload::Primary) => &self.primary,
            Kind::Base(Workload::Shadow) => &self.shadow,
            Kind::Base(Workload::Incoherent) => &self.incoherent,
            Kind::Secondary => &self.secondary,
            Kind::AreaShadow { .. } => &self.area.rays,
        }
    }
}

/// A configuration's structure, built: its name, the structure, the median build time
/// and the structure's bytes per input triangle.
struct Built<'a> {
    name: &'a str,
    structure: Structure,
    build_s: f64,
    bytes_per_triangle: f64,
}

/// Builds every configuration on `pool`, each up to three times for the median build
/// time. Every backend is built first and the measurements then go round robin
/// ([`measure`]); the price: all the backends' structures are in memory at once.
fn build_all<'a>(
    pool: &rayon::ThreadPool,
    shapes: &[Shape],
    triangles: usize,
    configs: &'a [(String, AccelOptions)],
    reps: usize,
) -> anyhow::Result<Vec<Built<'a>>> {
    let mut built = Vec::with_capacity(configs.len());
    for (name, options) in configs {
        let (structure, build_s, memory) = pool.install(|| -> anyhow::Result<_> {
            let mut times = Vec::new();
            let mut last = None;
            for _ in 0..reps.clamp(1, 3) {
                let (structure, seconds, memory) = Structure::build(name, shapes, options, last.is_none())?;
                times.push(seconds);
                last = Some((structure, memory));
            }
            let (structure, memory) = last.expect("at least one build");
            Ok((structure, median(&mut times), memory))
        })?;
        let bytes_per_triangle = memory as f64 / triangles.max(1) as f64;
        built.push(Built { name, structure, build_s, bytes_per_triangle });
    }
    Ok(built)
}

/// Times every (backend, workload) `reps` times on `pool` and makes their records.
///
/// The measurements go round robin, one run of each (backend, workload) in turn per
/// repetition, so that a shared machine's changing load falls on all of them alike.
/// Only the workloads of `kinds` that each configuration changes ([`runs`]).
fn measure(
    pool: &rayon::ThreadPool,
    built: &[Built],
    rays: &Rays,
    triangles: usize,
    (kinds, reps): (&[Kind], usize),
) -> Vec<Record> {
    let jobs: Vec<(usize, Kind)> = (0..built.len())
        .flat_map(|b| kinds.iter().map(move |&kind| (b, kind)))
        .filter(|&(b, kind)| runs(built[b].name, kind))
        .collect();
    let mut times = vec![(Vec::new(), Vec::new()); jobs.len()];
    for _ in 0..reps.max(1) {
        for (&(b, kind), (secs, cpu)) in jobs.iter().zip(&mut times) {
            let (t, c) = (Instant::now(), cpu_seconds());
            std::hint::black_box(pool.install(|| trace(&built[b].structure, kind, rays)));
            secs.push(t.elapsed().as_secs_f64());
            cpu.push(cpu_seconds() - c);
        }
    }
    let threads = pool.current_num_threads();
    jobs.iter()
        .zip(&mut times)
        .map(|(&(b, kind), (secs, cpu))| {
            let n = rays.of(kind).len();
            Record {
                backend: built[b].name.to_string(),
                workload: kind.name(),
                threads,
                triangles,
                build_s: built[b].build_s,
                mrays_per_s: n as f64 / median(secs) / 1e6,
                mrays_per_cpu_s: n as f64 / median(cpu) / 1e6,
                bytes_per_triangle: built[b].bytes_per_triangle,
                rays: n,
                vs_bvh: None,
                vs_bvh_cpu: None,
                vs_raw: None,
                vs_raw_cpu: None,
            }
        })
        .collect()
}

/// Whether configuration `name` measures workload `kind`. Packets only change camera
/// rays and batched shadow rays, and the BVH's packets (`bvh-packets`) only camera
/// rays: its occlusion batches are `bvh`'s; single-ray configurations cover the rest.
/// The raw Embree loops run what `bench_raw` has.
fn runs(name: &str, kind: Kind) -> bool {
    if bench_raw::is_raw(name) {
        bench_raw::measures(kind)
    } else if name == BVH_PACKETS {
        kind == Kind::Base(Workload::Primary)
    } else {
        !name.contains("-packets") || kind.uses_packets()
    }
}

/// What the numbers depend on: where Embree builds, and the ISA it runs.
fn print_notes() {
    eprintln!(
        "note: Embree builds on its own TBB pool with every core, whatever --threads says; \
         the BVH builds and both traverse on the rayon pool"
    );
    #[cfg(feature = "embree")]
    if let Ok(config) = snell::accel::embree::Config::from_env() {
        let isa = config.isa().map_or_else(|| "unknown".to_string(), |(i, why)| format!("{} ({why})", i.name()));
        eprintln!("note: Embree runs {isa}, with {}", config.describe());
    }
}

fn shapes_bounds(shapes: &[Shape]) -> snell::geom::Aabb {
    shapes.iter().fold(snell::geom::Aabb::EMPTY, |b, s| match s {
        Shape::Triangles(m) => b.union(m.bounds()),
        Shape::Spheres(s) => s.iter().filter(|s| s.is_valid()).fold(b, |b, s| b.union(s.bounds())),
    })
}

pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Each record's rates over our BVH's on the same workload, mesh and threads: a
/// packet configuration's (Embree's `-packets`) over `bvh-packets`' where it ran the
/// workload, like for like, all others' (`bvh-packets` too) over single-ray `bvh`'s.
fn fill_ratios(records: &mut [Record]) {
    let rates = |name: &str| -> Vec<(&'static str, usize, usize, f64, f64)> {
        records
            .iter()
            .filter(|r| r.backend == name)
            .map(|r| (r.workload, r.threads, r.triangles, r.mrays_per_s, r.mrays_per_cpu_s))
            .collect()
    };
    let (single, packets) = (rates("bvh"), rates(BVH_PACKETS));
    for r in records.iter_mut() {
        let find = |set: &[(&'static str, usize, usize, f64, f64)]| {
            set.iter().find(|b| b.0 == r.workload && b.1 == r.threads && b.2 == r.triangles).map(|b| (b.3, b.4))
        };
        let packet = r.backend.contains("-packets") && r.backend != BVH_PACKETS;
        let b = if packet { find(&packets).or_else(|| find(&single)) } else { find(&single) };
        r.vs_bvh = b.map(|b| r.mrays_per_s / b.0);
        r.vs_bvh_cpu = b.map(|b| r.mrays_per_cpu_s / b.1);
    }
}

/// CPU seconds (user + system) of this process so far, all its threads, ended ones
/// included (NaN where `getrusage` is missing).
pub(crate) fn cpu_seconds() -> f64 {
    #[cfg(unix)]
    {
        use nix::sys::resource::{UsageWho, getrusage};
        let seconds = |t: nix::sys::time::TimeVal| t.tv_sec() as f64 + t.tv_usec() as f64 * 1e-6;
        getrusage(UsageWho::RUSAGE_SELF).map_or(f64::NAN, |u| seconds(u.user_time()) + seconds(u.system_time()))
    }
    #[cfg(not(unix))]
    f64::NAN
}

fn write_json<R: serde::Serialize>(path: &Path, records: &[R]) -> anyhow::Result<()> {
    if records.is_empty() {
        bail!("no records to write");
    }
    let json = serde_json::to_string_pretty(records)?;
    std::fs::write(path, json + "\n").with_context(|| format!("{}: cannot write", path.display()))
}

mod table;
#[cfg(test)]
mod tests;
