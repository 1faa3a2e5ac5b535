//! The `snell` command line: a thin layer over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use snell::accel::{Backend, BuildQuality};

mod bench;

/// snell: a Whitted ray tracer for real scenes (Embree or a pure-Rust BVH).
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Print the version, the linked Embree and the backends of this build.
    Info,
    /// Render a scene file (.toml) or a model (.gltf, .glb, .obj).
    Render(RenderArgs),
    /// Measure both backends side by side: build time and Mrays/s per workload.
    Bench(bench::BenchArgs),
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file or model.
    scene: PathBuf,
    /// Output image (.png or .exr).
    #[arg(short, long, default_value = "out.png")]
    output: PathBuf,
    /// Intersection backend.
    #[arg(long, value_parser = parse_backend)]
    accel: Option<Backend>,
    /// Embree build quality.
    #[arg(long, value_parser = parse_quality)]
    quality: Option<BuildQuality>,
    /// Render threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

fn parse_backend(s: &str) -> Result<Backend, String> {
    s.parse().map_err(|e: snell::Error| e.to_string())
}

fn parse_quality(s: &str) -> Result<BuildQuality, String> {
    s.parse().map_err(|e: snell::Error| e.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Info) => info(),
        Some(Command::Render(args)) => render(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        None => render(&RenderArgs {
            scene: PathBuf::from("scenes/showcase.toml"),
            output: PathBuf::from("showcase.png"),
            accel: None,
            quality: None,
            threads: 0,
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("snell: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn info() -> anyhow::Result<()> {
    println!("snell {}", snell::VERSION);
    let names: Vec<_> = Backend::available().iter().map(|b| b.name()).collect();
    println!("backends: {} (default {})", names.join(", "), Backend::default_for_build());
    #[cfg(feature = "embree")]
    {
        let d = anyhow::Context::context(snell::accel::embree::library_info(), "cannot start Embree")?;
        println!("Embree {} (API {}, tasking {})", d.version, d.api_major, d.tasking_system);
        println!(
            "  ISA: {} (native packets: 4 {}, 8 {}, 16 {})",
            d.isa(),
            yes_no(d.native_ray4),
            yes_no(d.native_ray8),
            yes_no(d.native_ray16)
        );
        println!(
            "  ray masks {}, back-face culling {}, ignores invalid rays {}, spheres {}",
            yes_no(d.ray_mask),
            yes_no(d.backface_culling),
            yes_no(d.ignore_invalid_rays),
            yes_no(d.point_geometry)
        );
    }
    #[cfg(not(feature = "embree"))]
    println!("Embree: not built in (rebuild with default features to link it)");
    println!("CPU: {}", cpu_features());
    Ok(())
}

#[cfg(feature = "embree")]
fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn cpu_features() -> String {
    #[cfg(target_arch = "x86_64")]
    {
        let mut f = Vec::new();
        if std::arch::is_x86_feature_detected!("sse4.2") {
            f.push("SSE4.2");
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            f.push("AVX2");
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            f.push("AVX-512F");
        }
        f.join(" ")
    }
    #[cfg(not(target_arch = "x86_64"))]
    std::env::consts::ARCH.to_string()
}

fn render(args: &RenderArgs) -> anyhow::Result<()> {
    let _ = (&args.output, args.accel, args.quality, args.threads);
    anyhow::bail!(
        "{}: rendering is not implemented yet (the Whitted integrator is its own issue); \
         `snell info` and `snell bench` work",
        args.scene.display()
    )
}
