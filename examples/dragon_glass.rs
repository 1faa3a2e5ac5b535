//! `scenes/glass-dragon.toml` (the 871k-triangle Stanford dragon in glass on a
//! checkerboard, two point lights, 512×512 at 16 spp) rendered with every backend of the build (and, for Embree, with
//! and without camera-ray packets) in one run; prints build time, render time and
//! Mrays/s for each, and writes `dragon_glass.png` from the first. Then times camera
//! rays alone with and without Embree packets.
//!
//!     $ SNELL_ASSETS=../shared/assets cargo run --release --example dragon_glass [-- OUT.png]

use std::path::PathBuf;
use std::time::Instant;

use snell::accel::{self, AccelOptions, Backend};
use snell::integrator::{self, RenderOptions};
use snell::scene::Scene;

fn main() -> anyhow::Result<()> {
    let out = std::env::args_os().nth(1).map_or_else(|| PathBuf::from("dragon_glass.png"), PathBuf::from);
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/glass-dragon.toml");
    let start = Instant::now();
    let loaded = snell::scene::load(&path, &snell::scene::LoadOptions::default())?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let scene = loaded.scene;
    println!("loaded {} in {:.2} s", path.display(), start.elapsed().as_secs_f64());
    for &backend in Backend::available() {
        let options = AccelOptions { backend, ..integrator::accel_options(&scene.settings) };
        let start = Instant::now();
        let accel = accel::build_instanced(&scene.shapes, &scene.instances, &options)?;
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
    let accel = accel::build_instanced(
        &s.shapes,
        &s.instances,
        &AccelOptions { backend: Backend::Embree, ..AccelOptions::default() },
    )?;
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
