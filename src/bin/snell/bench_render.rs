//! `snell bench --render SCENE...`: whole renders (build + render) of scene files or
//! built-in scenes with each backend, side by side in one run, and how much of a
//! render's time is ours rather than the ray queries'.
//!
//! For each scene and thread count, every backend first builds its structure and
//! renders once untimed through a [`record::Recorder`], which writes down every ray
//! query the render makes (closest-hit and occlusion, single and batched) per render
//! thread, in order. Then, `--reps` times round robin over the backends, each backend
//! builds and renders anew, timed (wall clock and the process's CPU seconds, from
//! `getrusage`, so threads that have ended count), and replays its recorded queries on
//! its untimed structure alone, timed the same way ([`record::replay`]: the same
//! thread count, each thread the queries of the render thread of its index, batches as
//! batches, so Embree's packets are what the render used). The medians are reported.
//!
//! `own ns/ray` is (render CPU − query CPU) / rays: the CPU nanoseconds per ray spent
//! outside the accelerator (camera, shading, sampling, the film), where rays are the
//! render's own count (camera, shadow, reflected and refracted). A dispersive scene's
//! pre-pass also queries the accelerator: its queries are recorded and replayed, and
//! its time is in the render's, but its rays are not in the count. The recording holds
//! 40 bytes or so per ray; past `--record-limit` (shared by the backends) the rest of
//! the render's queries are answered but not recorded, and the query time is scaled
//! up from the recorded share (the output says so).

mod record;

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, bail};

use snell::accel::{self, Accel, Backend};
use snell::integrator::{self, RenderOptions};
use snell::scene::{Scene, builtin};

use record::{Answers, Recorder, Recording};

/// What to measure.
pub struct RenderBench {
    /// Scene files (.toml, or models), or built-in scene names.
    pub scenes: Vec<String>,
    /// Render threads (0: one per core), each measured.
    pub threads: Vec<usize>,
    /// Timed repetitions; the median is reported.
    pub reps: usize,
    /// Samples per pixel over the scene's.
    pub spp: Option<u32>,
    /// Image size over the scene's.
    pub size: Option<(u32, u32)>,
    /// Backends, in order; ratios are to the first.
    pub backends: Vec<Backend>,
    /// Most bytes the recordings of one scene and thread count may hold, all backends.
    pub record_limit: usize,
}

/// One measured (scene, backend, threads): a row of the table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Record {
    pub scene: String,
    pub backend: String,
    pub threads: usize,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    /// Rays the render traced, by its statistics.
    pub rays: u64,
    /// Ray queries the recording pass made (recorded or not).
    pub queries: usize,
    /// Of those, recorded and replayed.
    pub recorded: usize,
    pub build_s: f64,
    pub render_s: f64,
    pub total_cpu_s: f64,
    pub render_cpu_s: f64,
    /// Total (build + render) wall time over the first backend's.
    pub vs_first: f64,
    /// Total CPU time over the first backend's.
    pub vs_first_cpu: f64,
    pub mrays_per_s: f64,
    pub mrays_per_cpu_s: f64,
    /// Wall seconds of the replayed queries (scaled to all queries when capped).
    pub query_s: f64,
    /// CPU seconds of the replayed queries (scaled likewise).
    pub query_cpu_s: f64,
    /// Share of the render's CPU time inside the queries.
    pub in_queries: f64,
    /// CPU nanoseconds per ray outside the queries.
    pub own_ns_per_ray: f64,
    /// The replay answered as the render's queries were answered.
    pub replay_agrees: bool,
}

/// Wall and process CPU seconds at one moment.
#[derive(Clone, Copy)]
struct Clock {
    wall: Instant,
    cpu: f64,
}

impl Clock {
    fn now() -> Clock {
        Clock { wall: Instant::now(), cpu: crate::bench::cpu_seconds() }
    }

    /// (wall, CPU) seconds since `self`.
    fn since(self) -> (f64, f64) {
        (self.wall.elapsed().as_secs_f64(), crate::bench::cpu_seconds() - self.cpu)
    }
}

/// `--size WxH`.
pub fn parse_image_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}': expected WIDTHxHEIGHT"))?;
    match (w.parse::<u32>(), h.parse::<u32>()) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 => Ok((w, h)),
        _ => Err(format!("'{s}': expected WIDTHxHEIGHT, two positive whole numbers")),
    }
}

/// Measures every scene, prints the table, and returns its records.
///
/// # Errors
/// A scene that does not load or render, a backend this build lacks.
pub fn run(bench: &RenderBench) -> anyhow::Result<Vec<Record>> {
    if let Some(b) = bench.backends.iter().find(|b| !Backend::available().contains(b)) {
        bail!("--backends: {b} is not in this build (it has {:?})", Backend::available());
    }
    if bench.backends.is_empty() {
        bail!("--backends: name at least one");
    }
    let mut records = Vec::new();
    for spec in &bench.scenes {
        let mut scene = load_scene(spec)?;
        let s = &mut scene.settings;
        s.spp = bench.spp.unwrap_or(s.spp);
        (s.width, s.height) = bench.size.unwrap_or((s.width, s.height));
        scene.settings.check().with_context(|| spec.clone())?;
        integrator::extent::check_scene(&scene).with_context(|| spec.clone())?;
        integrator::memory::check(&scene).with_context(|| spec.clone())?;
        scene.camera_relative();
        for &threads in &bench.threads {
            scene.settings.threads = threads;
            records.extend(measure_scene(spec, &scene, bench)?);
        }
    }
    crate::print_stdout(&table(&records))?;
    Ok(records)
}

/// The scene `spec` names: a file, else a built-in scene of that name.
fn load_scene(spec: &str) -> anyhow::Result<Scene> {
    let path = Path::new(spec);
    if !path.exists()
        && let Some(scene) = builtin::by_name(spec)
    {
        return Ok(scene);
    }
    crate::load(path, &snell::LoadOptions::default())
}

/// One backend's untimed structure and the queries its render made.
struct Subject {
    backend: Backend,
    accel: Box<dyn Accel>,
    recording: Recording,
    rays: u64,
}

/// The timed figures of one repetition.
#[derive(Clone, Copy, Default)]
struct Sample {
    build: (f64, f64),
    render: (f64, f64),
    query: (f64, f64),
    answers: Answers,
}

/// Records each backend's render of `scene`, then times builds, renders and replays
/// round robin.
fn measure_scene(spec: &str, scene: &Scene, bench: &RenderBench) -> anyhow::Result<Vec<Record>> {
    let pool = accel::thread_pool(scene.settings.threads)?;
    let threads = pool.current_num_threads();
    let limit = bench.record_limit / bench.backends.len();
    let mut subjects = Vec::new();
    for &backend in &bench.backends {
        let accel = build(&pool, scene, backend)?;
        let recorder = Recorder::new(accel.as_ref(), threads, limit);
        let render = integrator::render_with(scene, &recorder, &RenderOptions::default())?;
        let recording = recorder.finish();
        let (recorded, dropped) = (recording.rays(), recording.dropped);
        let [single, occluded, batches, occluded_batches] = recording.call_counts();
        eprintln!(
            "{spec}, {backend}, {threads} threads: {} rays; {recorded} queries recorded{} in {single} intersect, \
             {occluded} occluded, {batches} intersect_batch and {occluded_batches} occluded_batch calls",
            render.stats.total_rays(),
            if dropped > 0 { format!(" ({dropped} more not: --record-limit)") } else { String::new() }
        );
        subjects.push(Subject { backend, accel, recording, rays: render.stats.total_rays() });
    }
    let mut samples = vec![Vec::new(); subjects.len()];
    for _ in 0..bench.reps.max(1) {
        for (subject, samples) in subjects.iter().zip(&mut samples) {
            samples.push(time_once(&pool, scene, subject)?);
        }
    }
    let mut records: Vec<Record> =
        subjects.iter().zip(&samples).map(|(s, samples)| record_of(spec, scene, threads, s, samples)).collect();
    let (first, first_cpu) = (records[0].build_s + records[0].render_s, records[0].total_cpu_s);
    for r in &mut records {
        r.vs_first = (r.build_s + r.render_s) / first;
        r.vs_first_cpu = r.total_cpu_s / first_cpu;
    }
    Ok(records)
}

/// Builds `backend`'s structure over `scene` on `pool`, at the scene's build quality.
fn build(pool: &rayon::ThreadPool, scene: &Scene, backend: Backend) -> anyhow::Result<Box<dyn Accel>> {
    let mut settings = scene.settings.clone();
    settings.accel = Some(backend);
    let options = integrator::accel_options(&settings);
    Ok(pool.install(|| accel::build_instanced(&scene.shapes, &scene.instances, &options))?)
}

/// One timed build and render of `scene` with the subject's backend, then the timed
/// replay of its recorded queries on its own structure.
fn time_once(pool: &rayon::ThreadPool, scene: &Scene, subject: &Subject) -> anyhow::Result<Sample> {
    let start = Clock::now();
    let accel = build(pool, scene, subject.backend)?;
    let built = Clock::now();
    let render = integrator::render_with(scene, accel.as_ref(), &RenderOptions::default())?;
    let render_time = built.since();
    let build_time = (built.wall.duration_since(start.wall).as_secs_f64(), built.cpu - start.cpu);
    std::hint::black_box(&render);
    drop(accel);
    let replayed = Clock::now();
    let answers = record::replay(pool, subject.accel.as_ref(), &subject.recording);
    Ok(Sample { build: build_time, render: render_time, query: replayed.since(), answers })
}

/// The record of one subject from its samples: medians of each figure.
fn record_of(spec: &str, scene: &Scene, threads: usize, subject: &Subject, samples: &[Sample]) -> Record {
    let median = |f: &dyn Fn(&Sample) -> f64| crate::bench::median(&mut samples.iter().map(f).collect::<Vec<_>>());
    let recorded = subject.recording.rays();
    let queries = recorded + subject.recording.dropped;
    let scale = if recorded == 0 { f64::NAN } else { queries as f64 / recorded as f64 };
    let (build_s, render_s) = (median(&|s| s.build.0), median(&|s| s.render.0));
    let render_cpu_s = median(&|s| s.render.1);
    let total_cpu_s = median(&|s| s.build.1 + s.render.1);
    let query_s = median(&|s| s.query.0) * scale;
    let query_cpu_s = median(&|s| s.query.1) * scale;
    let rays = subject.rays as f64;
    let s = &scene.settings;
    Record {
        scene: spec.to_string(),
        backend: subject.backend.to_string(),
        threads,
        width: s.width,
        height: s.height,
        spp: s.spp,
        rays: subject.rays,
        queries,
        recorded,
        build_s,
        render_s,
        total_cpu_s,
        render_cpu_s,
        vs_first: f64::NAN,
        vs_first_cpu: f64::NAN,
        mrays_per_s: rays / render_s / 1e6,
        mrays_per_cpu_s: rays / render_cpu_s / 1e6,
        query_s,
        query_cpu_s,
        in_queries: query_cpu_s / render_cpu_s,
        own_ns_per_ray: (render_cpu_s - query_cpu_s) / rays * 1e9,
        replay_agrees: samples.iter().all(|s| s.answers == subject.recording.answers()),
    }
}

/// The records as a table, with a line under it for each capped recording or replay
/// that disagreed.
pub fn table(records: &[Record]) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<28} {:<7} {:>3} {:>13} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9} {:>7} {:>9}",
        "scene",
        "backend",
        "thr",
        "size×spp",
        "rays",
        "build s",
        "render s",
        "vs 1st",
        "cpu s",
        "vs(cpu)",
        "Mrays/s",
        "Mr/cpu-s",
        "query cpu",
        "in qry",
        "own ns/r"
    );
    let mut notes = Vec::new();
    for r in records {
        let size = format!("{}²×{}", r.width, r.spp);
        let size = if r.width == r.height { size } else { format!("{}×{}×{}", r.width, r.height, r.spp) };
        let _ = writeln!(
            out,
            "{:<28} {:<7} {:>3} {:>13} {:>8.2}M {:>8.3} {:>8.3} {:>7.2}× {:>8.3} {:>7.2}× {:>8.2} {:>8.2} {:>9.3} {:>6.1}% {:>9.0}",
            r.scene,
            r.backend,
            r.threads,
            size,
            r.rays as f64 / 1e6,
            r.build_s,
            r.render_s,
            r.vs_first,
            r.total_cpu_s,
            r.vs_first_cpu,
            r.mrays_per_s,
            r.mrays_per_cpu_s,
            r.query_cpu_s,
            100.0 * r.in_queries,
            r.own_ns_per_ray
        );
        if r.recorded < r.queries {
            notes.push(format!(
                "note: {} {} {} threads: --record-limit reached, {} of {} queries replayed, query time scaled up",
                r.scene, r.backend, r.threads, r.recorded, r.queries
            ));
        }
        if !r.replay_agrees {
            notes.push(format!(
                "warning: {} {} {} threads: the replay answered otherwise",
                r.scene, r.backend, r.threads
            ));
        }
    }
    for n in notes {
        let _ = writeln!(out, "{n}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use record::Call;

    fn spheres() -> String {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/lecture-spheres.toml").display().to_string()
    }

    /// The lecture's spheres at 24×24, 1 spp, one thread: 576 camera rays in the four
    /// tiles' batches, reflections and refractions one by one, shadow rays as the
    /// occlusion queries; every ray the statistics count is recorded, and replaying the
    /// recording makes the same calls on the same rays with the same answers.
    #[test]
    fn a_recorded_render_replays_every_query_it_made() {
        let mut scene = load_scene(&spheres()).expect("the spheres load");
        (scene.settings.width, scene.settings.height, scene.settings.spp, scene.settings.threads) = (24, 24, 1, 1);
        let pool = accel::thread_pool(1).expect("a pool");
        for &backend in Backend::available() {
            let accel = build(&pool, &scene, backend).expect("a build");
            let recorder = Recorder::new(accel.as_ref(), 1, 1 << 30);
            let stats = integrator::render_with(&scene, &recorder, &RenderOptions::default()).expect("a render").stats;
            let recording = recorder.finish();
            assert_eq!((recording.logs.len(), recording.dropped), (1, 0));
            assert_eq!(recording.rays() as u64, stats.total_rays(), "{backend}");
            let [single, occluded, batches, occluded_batches] = recording.call_counts();
            assert_eq!(batches, 4, "{backend}: one camera batch per 16×16 tile");
            let log = &recording.logs[0];
            let batched: usize =
                log.calls.iter().map(|c| if let Call::IntersectBatch(n) = c { *n as usize } else { 0 }).sum();
            assert_eq!(batched as u64, stats.camera_rays);
            assert_eq!(stats.camera_rays, 24 * 24);
            assert_eq!(single as u64, stats.reflection_rays + stats.refraction_rays, "{backend}");
            let shadow = occluded
                + log.calls.iter().map(|c| if let Call::OccludedBatch(n) = c { *n as usize } else { 0 }).sum::<usize>();
            assert_eq!(shadow as u64, stats.shadow_rays, "{backend}: {occluded_batches} batches");
            let answers = recording.answers();
            assert!(answers.hits > 0 && answers.blocked > 0, "{backend}: {answers:?}");
            assert_eq!(pool.install(|| record::replay(&pool, accel.as_ref(), &recording)), answers, "{backend}");
            // Replayed through a second recorder, the calls and rays are the render's.
            let again = Recorder::new(accel.as_ref(), 1, 1 << 30);
            assert_eq!(record::replay_log(&again, log), answers);
            let again = again.finish();
            assert_eq!(again.logs[0].calls, log.calls, "{backend}");
            assert_eq!(again.logs[0].rays, log.rays, "{backend}");
        }
    }

    /// Past the limit the queries are answered and counted but not recorded, and what
    /// is recorded stays within it.
    #[test]
    fn the_record_limit_holds() {
        let mut scene = load_scene(&spheres()).expect("the spheres load");
        (scene.settings.width, scene.settings.height, scene.settings.spp, scene.settings.threads) = (32, 32, 4, 1);
        let pool = accel::thread_pool(1).expect("a pool");
        let accel = build(&pool, &scene, Backend::Bvh).expect("a build");
        let limit = 256 << 10;
        let recorder = Recorder::new(accel.as_ref(), 1, limit);
        let stats = integrator::render_with(&scene, &recorder, &RenderOptions::default()).expect("a render").stats;
        let recording = recorder.finish();
        assert!(recording.dropped > 0);
        assert_eq!((recording.rays() + recording.dropped) as u64, stats.total_rays());
        let log = &recording.logs[0];
        let held = log.rays.capacity() * size_of::<snell::geom::Ray>() + log.calls.capacity() * size_of::<Call>();
        assert!(held <= limit, "{held} bytes held");
        assert!(held > limit / 4, "{held} bytes held: most of the limit is used");
    }

    /// A run makes one row per backend and thread count, the first backend's ratios 1,
    /// the replays agreeing, all queries recorded; a missing scene is one line naming it.
    #[test]
    fn a_run_has_a_row_per_backend_and_thread_count() {
        let bench = RenderBench {
            scenes: vec![spheres()],
            threads: vec![1, 2],
            reps: 1,
            spp: Some(1),
            size: Some((16, 16)),
            backends: Backend::available().to_vec(),
            record_limit: 1 << 30,
        };
        let records = run(&bench).expect("a run");
        let rows: Vec<(String, usize)> = records.iter().map(|r| (r.backend.clone(), r.threads)).collect();
        let names = Backend::available().iter().map(|b| b.to_string());
        let expected: Vec<(String, usize)> =
            [1, 2].into_iter().flat_map(|t| names.clone().map(move |b| (b, t))).collect();
        assert_eq!(rows, expected);
        for r in &records {
            assert!(r.replay_agrees, "{r:?}");
            assert_eq!((r.queries, r.recorded), (r.rays as usize, r.rays as usize), "{r:?}");
            assert_eq!((r.width, r.height, r.spp), (16, 16, 1));
            // Timings of a 16×16 render are noise (the replay may even take longer than the
            // render): only that they are numbers.
            assert!(r.own_ns_per_ray.is_finite() && r.in_queries.is_finite() && r.in_queries >= 0.0, "{r:?}");
        }
        assert_eq!(records[0].vs_first, 1.0);
        assert_eq!(table(&records).lines().count(), 1 + records.len());
        let missing = RenderBench { scenes: vec!["no-such-scene.toml".into()], ..bench };
        let e = format!("{:#}", run(&missing).expect_err("no such scene"));
        assert!(e.contains("no-such-scene.toml") && !e.contains('\n'), "{e}");
    }
}
