//! Load time and peak memory of model files: one file per process, so that the peak
//! (VmHWM) is that file's alone.
//!
//! `cargo run --release --example load_stats -- FILE...` (default: the dragon as .glb
//! and its 202k-triangle .obj from `SNELL_ASSETS`).

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use snell::geom::Shape;
use snell::scene;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [flag, file] = args.as_slice()
        && flag == "--one"
    {
        let t = Instant::now();
        let loaded = scene::load(std::path::Path::new(file), &scene::LoadOptions::default())?;
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
        let s = loaded.scene;
        let seconds = t.elapsed().as_secs_f64();
        let triangles: usize = s.shapes.iter().map(|s| if let Shape::Triangles(m) = s { m.len() } else { 0 }).sum();
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        let peak = status.lines().find(|l| l.starts_with("VmHWM")).unwrap_or("VmHWM: ?").split_whitespace().nth(1);
        println!("{file}: {seconds:.3} s, {triangles} triangles, peak {} kB", peak.unwrap_or("?"));
        return Ok(());
    }
    let files: Vec<PathBuf> = if args.is_empty() {
        let assets = PathBuf::from(std::env::var("SNELL_ASSETS").unwrap_or_else(|_| "../shared/assets".into()));
        ["meshes/stanford_dragon_vrip.glb", "meshes/stanford_dragon_vrip_res2.obj"]
            .iter()
            .map(|f| assets.join(f))
            .collect()
    } else {
        args.iter().map(PathBuf::from).collect()
    };
    let me = std::env::current_exe()?;
    for file in files {
        let status = Command::new(&me).arg("--one").arg(&file).status()?;
        anyhow::ensure!(status.success(), "{}: loading failed", file.display());
    }
    Ok(())
}
