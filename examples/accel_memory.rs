//! Memory of an accelerator build per triangle and per instance, one build per
//! process so that the peak is that build's alone: the constants of
//! `snell::scene::budget` come from this.
//!
//! `cargo run --release --example accel_memory` measures every backend and quality on
//! generated meshes (from 20 to 5.2M triangles) and the dragon from `SNELL_ASSETS`,
//! then a 320-triangle sphere instanced 10 000 times. Per build it prints the
//! structure's own bytes (`AccelInfo::memory_bytes`), the growth of the resident set
//! at its peak during the build (`VmHWM`, reset through `/proc/self/clear_refs`) and
//! after it, and the growth of the address space (`VmSize`), all per triangle (or
//! per instance).

use std::process::Command;

use glam::{Affine3A, Vec3};

use snell::accel::{self, AccelOptions, Backend, BuildQuality};
use snell::geom::shape::generate;
use snell::geom::{Instance, Shape};
use snell::scene;

/// A `/proc/self/status` field, in bytes.
fn status(field: &str) -> u64 {
    let text = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let line = text.lines().find(|l| l.starts_with(field)).unwrap_or("");
    line.split_whitespace().nth(1).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0) * 1024
}

fn mesh(spec: &str) -> anyhow::Result<Vec<Shape>> {
    if let Some(n) = spec.strip_prefix("soup:") {
        return Ok(vec![Shape::Triangles(generate::triangle_soup(n.parse()?, 0.01, 7).into())]);
    }
    if let Some(l) = spec.strip_prefix("sphere:") {
        return Ok(vec![Shape::Triangles(generate::icosphere(Vec3::ZERO, 1.0, l.parse()?).into())]);
    }
    let loaded = scene::load(std::path::Path::new(spec), &scene::LoadOptions::default())?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    Ok(loaded.scene.shapes.into_iter().filter(|s| matches!(s, Shape::Triangles(_))).collect())
}

fn one(backend: &str, quality: &str, spec: &str, instances: usize) -> anyhow::Result<()> {
    let shapes = mesh(spec)?;
    let triangles: usize = shapes.iter().map(Shape::len).sum();
    let placed: Vec<Instance> = (0..instances)
        .filter_map(|k| Instance::new(0, Affine3A::from_translation(Vec3::new(3.0 * k as f32, 0.0, 0.0))))
        .collect();
    let options = AccelOptions {
        backend: backend.parse::<Backend>()?,
        quality: quality.parse::<BuildQuality>()?,
        ..AccelOptions::default()
    };
    let pool = accel::thread_pool(0)?;
    std::fs::write("/proc/self/clear_refs", "5")?;
    let (rss, size) = (status("VmRSS"), status("VmSize"));
    let built = pool.install(|| accel::build_instanced(&shapes, &placed, &options))?;
    let (peak, after, size_after) = (status("VmHWM"), status("VmRSS"), status("VmSize"));
    let per = if instances > 0 { instances } else { triangles } as f64;
    let unit = if instances > 0 { "instance" } else { "triangle" };
    println!(
        "{backend:6} {quality:6} {spec:40} {triangles:>9} tris {instances:>6} inst: per {unit}: own {:7.1}  peak {:7.1}  kept {:7.1}  address space {:7.1}",
        built.info().memory_bytes as f64 / per,
        peak.saturating_sub(rss) as f64 / per,
        after.saturating_sub(rss) as f64 / per,
        size_after.saturating_sub(size) as f64 / per,
    );
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [flag, backend, quality, spec, instances] = args.as_slice()
        && flag == "--one"
    {
        return one(backend, quality, spec, instances.parse()?);
    }
    let assets = std::env::var("SNELL_ASSETS").unwrap_or_else(|_| "../shared/assets".into());
    let dragon = format!("{assets}/meshes/stanford_dragon_vrip.glb");
    let specs = ["sphere:1", "sphere:3", "soup:20000", "sphere:6", "soup:1000000", &dragon, "sphere:9"];
    let me = std::env::current_exe()?;
    let run = |backend: &str, quality: &str, spec: &str, instances: usize| -> anyhow::Result<()> {
        let ok = Command::new(&me).args(["--one", backend, quality, spec, &instances.to_string()]).status()?.success();
        anyhow::ensure!(ok, "{backend} {quality} {spec}: failed");
        Ok(())
    };
    for backend in Backend::available() {
        for quality in ["low", "medium", "high"] {
            for spec in specs {
                run(backend.name(), quality, spec, 0)?;
            }
            run(backend.name(), quality, "sphere:2", 10_000)?;
        }
    }
    Ok(())
}
