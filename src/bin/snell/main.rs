//! The `snell` command line: arguments to the library, the library's answer to an exit
//! code. Each command is its own module.

use std::path::Path;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod bench_raw;
mod bench_render;
mod compare;
mod farm;
mod info;
mod merge;
mod render;
mod tradeoff;

/// snell: a Whitted ray tracer for real scenes (Embree or a pure-Rust BVH).
///
/// Without a command, renders the built-in showcase scene to showcase.png.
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
    /// Render a scene file (.toml) or a model (.gltf, .glb, .obj) to PNG or EXR; flags
    /// override the scene's settings; a signal (Ctrl-C, SIGTERM, SIGUSR1) keeps the tiles
    /// done in OUT.partial.exr, which --resume completes; --part renders a part of the
    /// image for a render farm.
    Render(render::RenderArgs),
    /// Put the parts of an image (snell render --part) together, bit for bit the image
    /// one render would give, after checking they are all there and of one render.
    Merge(merge::MergeArgs),
    /// Measure both backends side by side: build time and Mrays/s per workload; with
    /// --render, whole renders of scenes and the share of their time in ray queries.
    Bench(bench::BenchArgs),
    /// Sweep each quality knob alone against a reference render: time against error
    /// (RMSE, relative MSE, ꟻLIP), as CSV, SVG plots and a markdown summary.
    Tradeoff(tradeoff::TradeoffArgs),
    /// Compare an image with a reference of the same size (.exr or .png): mean ꟻLIP,
    /// the share of visibly different pixels, RMSE and relative MSE.
    Compare(compare::CompareArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Info) => info::run(),
        Some(Command::Render(args)) => render::run(&args),
        Some(Command::Merge(args)) => merge::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Tradeoff(args)) => tradeoff::run(&args),
        Some(Command::Compare(args)) => compare::run(&args),
        None => render::run(&render::RenderArgs::showcase()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`snell info | head`) is not an error.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("snell: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Loads `path` and prints its warnings ([`warn`]).
///
/// # Errors
/// The load's error, as one line naming the file once ([`load_error`]).
pub(crate) fn load(path: &Path, options: &snell::LoadOptions) -> anyhow::Result<snell::Scene> {
    let loaded = snell::load(path, options).map_err(|e| load_error(path, e))?;
    warn(&loaded.warnings);
    Ok(loaded.scene)
}

/// Prints the library's warnings to standard error, `warning: ` before each.
pub(crate) fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// A failed load as one line naming the file once. [`snell::Error::Load`] names the file
/// at fault itself (the scene, or a model, texture or include it names) and the place
/// in it, compiler style; other errors get the scene's path in front.
fn load_error(scene: &Path, e: snell::Error) -> anyhow::Error {
    if matches!(e, snell::Error::Load { .. }) {
        e.into()
    } else {
        anyhow::Error::new(e).context(format!("cannot load {}", scene.display()))
    }
}

/// True when `e` comes from writing to a closed pipe.
pub(crate) fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.downcast_ref::<std::io::Error>().is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe))
}

/// Writes `text` to standard output; a closed pipe comes back as an error that
/// `main` treats as success.
pub(crate) fn print_stdout(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(text.as_bytes())?;
    stdout.flush()?;
    Ok(())
}
