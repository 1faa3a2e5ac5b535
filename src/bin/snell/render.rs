//! `snell render`: a scene file or model to an image, the flags over the scene's
//! settings, with a progress bar; the image in parts for a render farm (`--part`,
//! [`crate::farm`]); checkpoints of the tiles done, now and then and when a signal
//! (Ctrl-C, SIGTERM, SIGUSR1) stops the render, which `--resume` completes.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use snell::color::Rgb;
use snell::film::parts::{PartInfo, TileGrid};
use snell::film::{self, Film, ImageFormat};
use snell::scene::builtin;
use snell::scene::settings::{
    AcneMethod, Backend, BuildQuality, CameraRelative, DispersionMode, FresnelModel, Overrides, SpectralMode,
};
use snell::shading::environment::{Environment, EnvironmentSource};
use snell::{LoadOptions, RenderOptions, Scene, integrator};

use crate::farm::{self, PartArg, Task};

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (.toml) or model (.gltf, .glb, .obj); `showcase`, `showcase-far` or
    /// `showcase-area` (soft shadows from area lights) for a built-in scene.
    scene: PathBuf,
    /// Output image: .png (sRGB, 8-bit) or .exr (linear float).
    #[arg(short, long, default_value = "out.png")]
    output: PathBuf,
    /// Intersect camera rays one by one instead of as Embree packets.
    #[arg(long)]
    no_packets: bool,
    /// Trace each camera sample's ray tree depth first, every shadow ray on its own,
    /// instead of a pixel's trees level by level with their shadow rays answered
    /// together: the same image, bit for bit (to compare the two).
    #[arg(long)]
    depth_first: bool,
    /// A bare model's up axis (y, -y, z, -z, x, -x), turned to +Y before it is framed;
    /// default +Y, glTF's convention. Scene files set `up` on each include instead.
    #[arg(long)]
    up: Option<snell::scene::load::UpAxis>,
    /// What rays that leave the scene see: an equirectangular radiance image (.hdr,
    /// .exr; +Y up, its centre column facing −Z), or a constant radiance R,G,B (or one
    /// number); replaces the scene file's `[environment]`.
    #[arg(long, value_name = "FILE|COLOR", value_parser = parse_environment)]
    environment: Option<Environment>,
    /// The environment (this command's or the scene file's) also lights the scene, by
    /// SAMPLES shadow rays per shading point (default 16), in place of the default key
    /// and fill lights; a scene's own lights stay.
    #[arg(long, value_name = "SAMPLES", num_args = 0..=1, default_missing_value = "16",
          value_parser = clap::value_parser!(u32).range(1..=4096))]
    environment_light: Option<u32>,
    /// Render part K of N (0-based; the tiles dealt along a Z-order curve) to a part
    /// file (.exr) for `snell merge`; `auto`: K and N from the scheduler
    /// (SLURM_ARRAY_TASK_ID with the array's size, or JOB_COMPLETION_INDEX with
    /// --parts). `{part}` in -o is K.
    #[arg(long, value_name = "K/N|auto", value_parser = farm::parse_part)]
    part: Option<PartArg>,
    /// Parts per frame for --part auto: needed with JOB_COMPLETION_INDEX, checked
    /// against a Slurm array's size.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65536))]
    parts: Option<u32>,
    /// The camera to render, by name or 0-based index; `all` with --part auto spreads
    /// every camera over the tasks (task T: camera T / N, part T mod N; `{camera}` in -o).
    #[arg(long, value_name = "NAME|INDEX|all")]
    camera: Option<String>,
    /// Render only the tiles a checkpoint lacks: FILE, or without one the output's own
    /// checkpoint (OUT.partial.exr) when it exists; same bits as an uninterrupted render.
    #[arg(long, value_name = "FILE", num_args = 0..=1)]
    resume: Option<Option<PathBuf>>,
    /// Seconds between checkpoints of the tiles done to OUT.partial.exr (0: only when
    /// a signal stops the render).
    #[arg(long, value_name = "SECONDS", default_value_t = 60)]
    checkpoint: u64,
    #[command(flatten)]
    settings: SettingsArgs,
}

/// `--environment`: one number or three, comma-separated, is a colour; anything else
/// names an image, which must be a readable file.
fn parse_environment(s: &str) -> Result<Environment, String> {
    let numbers: Option<Vec<f32>> = s.split(',').map(|x| x.trim().parse::<f32>().ok()).collect();
    let env = match numbers.as_deref() {
        Some(&[v]) => Environment::color(Rgb::splat(v)),
        Some(&[r, g, b]) => Environment::color(Rgb::new(r, g, b)),
        Some(_) => return Err(format!("'{s}': a colour is one number or three (R,G,B)")),
        None => {
            let path = PathBuf::from(s);
            snell::files::check_regular(&path).map_err(|e| format!("'{s}': {e}"))?;
            Environment { source: EnvironmentSource::Image(path), intensity: 1.0, rotation: 0.0, light: None }
        }
    };
    env.check().map_err(|m| format!("'{s}': {m}"))?;
    Ok(env)
}

/// The flags that override the scene's settings: a scene file's `[render]` keys, with
/// the same values (`--max-depth 3` is `max_depth = 3`).
#[derive(clap::Args, Default)]
struct SettingsArgs {
    /// Image width in pixels.
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel (rounded up to a square: n×n stratified samples).
    #[arg(long)]
    spp: Option<u32>,
    /// Deepest recursion of reflected and refracted rays (0: camera rays only).
    #[arg(long)]
    max_depth: Option<u32>,
    /// Intersection backend: embree or bvh.
    #[arg(long)]
    accel: Option<Backend>,
    /// Build quality: Embree's (low, medium, high), and `high` gives our BVH spatial
    /// splits too.
    #[arg(long)]
    quality: Option<BuildQuality>,
    /// Render threads (0: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Fresnel equations for dielectrics: exact or schlick.
    #[arg(long)]
    fresnel: Option<FresnelModel>,
    /// Shadow-acne avoidance: `robust` (Wächter & Binder offset) or an epsilon (t > ε).
    #[arg(long)]
    acne: Option<AcneMethod>,
    /// Let shadow rays pass dielectrics, weighted by their Fresnel transmittance
    /// (`--transmissive-shadows=false` turns it off).
    #[arg(long, value_name = "BOOL", num_args = 0..=1, require_equals = true, default_missing_value = "true")]
    transmissive_shadows: Option<bool>,
    /// Branches whose throughput falls below this (max over channels) are not traced.
    #[arg(long)]
    throughput_cutoff: Option<f32>,
    /// Shadow rays per shading point of every area light and of an environment that
    /// lights the scene, over their own `samples`.
    #[arg(long)]
    light_samples: Option<u32>,
    /// Transport: `auto` (spectral only for dispersive scenes), `rgb`, or N wavelengths
    /// (1 to 64).
    #[arg(long)]
    spectral: Option<SpectralMode>,
    /// What a dispersive refraction does in spectral transport: `hero` (the refracted
    /// ray keeps the sample's hero wavelength), `split` (one refracted ray per
    /// wavelength), or `auto` (chosen per scene by a pre-pass, with the reason shown).
    #[arg(long)]
    dispersion: Option<DispersionMode>,
    /// Where the render's f32 coordinates are centred: `auto` (on the camera when the
    /// scene lies far from its origin, where that gains precision), `on` (always on the
    /// camera) or `off` (the scene's own coordinates).
    #[arg(long)]
    camera_relative: Option<CameraRelative>,
    /// Most memory the render may take, checked before it is spent: MiB, or a size
    /// with a unit (`6GiB`, `6000MB`). Default: 80% of the smallest of the physical
    /// memory, `ulimit -v` and the cgroup's limit.
    #[arg(long, value_parser = snell::scene::budget::parse_size)]
    memory_limit: Option<u64>,
    /// Most memory one decoded texture may take (linear float RGBA with its mip maps,
    /// about 21 B per texel): MiB, or a size with a unit. Default 2 GiB; all textures
    /// together may take the larger of this and 8 GiB, within the memory limit.
    #[arg(long, value_parser = snell::scene::budget::parse_size)]
    texture_budget: Option<u64>,
}

impl SettingsArgs {
    fn overrides(&self) -> Overrides {
        Overrides {
            width: self.width,
            height: self.height,
            spp: self.spp,
            max_depth: self.max_depth,
            accel: self.accel,
            quality: self.quality,
            fresnel: self.fresnel,
            acne: self.acne,
            spectral: self.spectral,
            dispersion: self.dispersion,
            camera_relative: self.camera_relative,
            throughput_cutoff: self.throughput_cutoff,
            light_samples: self.light_samples,
            transmissive_shadows: self.transmissive_shadows,
            threads: self.threads,
            memory_limit: self.memory_limit,
            texture_budget: self.texture_budget,
        }
    }
}

impl RenderArgs {
    /// `snell` without arguments: the built-in showcase to `showcase.png`.
    pub fn showcase() -> Self {
        RenderArgs {
            scene: PathBuf::from("showcase"),
            output: PathBuf::from("showcase.png"),
            no_packets: false,
            depth_first: false,
            up: None,
            environment: None,
            environment_light: None,
            part: None,
            parts: None,
            camera: None,
            resume: None,
            checkpoint: 60,
            settings: SettingsArgs::default(),
        }
    }
}

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    // Refuse a bad output before any work: its format, and whether its folder takes a
    // file (made and removed at once), so a read-only place fails now, not after the render.
    ImageFormat::from_path(&args.output)?;
    // An output named for its task (`{part}`, `{camera}`) is checked once it is named.
    if !args.output.to_string_lossy().contains('{') {
        film::output::check_writable(&args.output)?;
    }
    // What the scene is made of, for the part files and checkpoints: every file read.
    snell::files::log_digests();
    let mut scene = scene(args)?;
    let (task, output) = task(args, &mut scene)?;
    if args.part.is_some() && ImageFormat::from_path(&output)? != ImageFormat::Exr {
        anyhow::bail!("--part: {} must be .exr, a part file for snell merge", output.display());
    }
    if output != args.output {
        film::output::check_writable(&output)?;
    }
    let label =
        if scene.source.is_some() { file_name(&args.scene) } else { format!("built-in {}", args.scene.display()) };
    let info = part_info(args, &scene, &task, label)?;
    scene.settings.check()?;
    // A scene f32 cannot render is named in the user's coordinates, before rebasing;
    // rebased in place, the scene is not copied by the render.
    snell::integrator::extent::check_scene(&scene)?;
    scene.camera_relative();
    let resumed = farm::resume_from(args.resume.as_ref(), &output, &info)?;
    let base = Arc::new(match resumed {
        Some((film, found, path)) => {
            let (held, wanted) = found.progress();
            say(&format!("resuming from {}: {held} of {wanted} tiles done\n", path.display()))?;
            Base { film, info: found }
        }
        None => Base { film: Film::new(info.width, info.height), info },
    });
    let partial = film::partial_path(&output);
    let (film, info) = match render_missing(args, &scene, &base, &partial)? {
        Some(render) => base.with(&render.film, &render.rendered),
        None => (base.film.clone(), base.info.clone()),
    };
    if !info.is_complete() {
        film::parts::write_part(&film, &info, &partial)?;
        let (held, wanted) = info.progress();
        anyhow::bail!(
            "interrupted after {held}/{wanted} tiles; wrote them to {} (finish with --resume)",
            partial.display()
        )
    }
    if args.part.is_some() {
        film::parts::write_part(&film, &info, &output)?;
    } else {
        film.write(&output)?;
    }
    // The checkpoint is superseded by the finished image.
    if partial.exists() {
        std::fs::remove_file(&partial)?;
    }
    say(&format!("wrote {}\n", output.display()))
}

/// The scene's file name (the label of its content hash: the folder may move).
fn file_name(path: &std::path::Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The flags' changes to the scene (environment, camera, settings), and the task and
/// output file of this render.
fn task(args: &RenderArgs, scene: &mut Scene) -> anyhow::Result<(Task, PathBuf)> {
    if let Some(env) = &args.environment {
        scene.environment = Some(env.clone());
    }
    if let Some(samples) = args.environment_light {
        let Some(env) = scene.environment.as_mut() else {
            anyhow::bail!("--environment-light: the scene has no environment (give --environment FILE|COLOR)");
        };
        env.light = Some(samples);
    }
    if args.environment.is_some() || args.environment_light.is_some() {
        snell::scene::defaults::relight(scene);
    }
    scene.settings.apply(&args.settings.overrides());
    let all = args.camera.as_deref() == Some("all");
    let frames = if all { Some(camera_count(scene)?) } else { None };
    let task = match args.part {
        None if all => anyhow::bail!("--camera all: spreads the cameras over a job array's tasks, with --part auto"),
        None => Task { part: 0, parts: 1, frame: None },
        Some(PartArg::Given(_, _)) if all => anyhow::bail!("--camera all: needs --part auto, not a given part"),
        Some(PartArg::Given(part, parts)) => Task { part, parts, frame: None },
        Some(PartArg::Auto) => farm::task_from_env(&|name| std::env::var(name).ok(), args.parts, frames)?,
    };
    match (task.frame, &args.camera) {
        (Some(frame), _) => select_camera(scene, &frame.to_string())?,
        (None, Some(which)) => select_camera(scene, which)?,
        (None, None) => {}
    }
    let auto = args.part == Some(PartArg::Auto);
    Ok((task, farm::expand_output(&args.output, &task, auto, frames.unwrap_or(1))?))
}

/// How many cameras `--camera all` spans: the scene's, at least one.
fn camera_count(scene: &Scene) -> anyhow::Result<u32> {
    match scene.cameras.len() {
        0 => anyhow::bail!("--camera all: the scene names no cameras (it renders its default view)"),
        n => Ok(u32::try_from(n)?),
    }
}

/// Makes the camera `which` names (a name or an index) the one rendered.
fn select_camera(scene: &mut Scene, which: &str) -> anyhow::Result<()> {
    scene.select_camera(which).map_err(|e| anyhow::anyhow!("--camera {which}: {e}"))
}

/// The camera rendered, as its part file names it: `INDEX 'NAME'` of the scene's list,
/// however it was selected, or empty for the scene's default view.
fn camera_label(scene: &Scene) -> String {
    let listed = scene.cameras.iter().position(|c| scene.camera.as_ref() == Some(&c.camera));
    listed.map(|i| format!("{i} '{}'", scene.cameras[i].name)).unwrap_or_default()
}

/// What this render's part file (or checkpoint) says of itself, no tile done yet.
fn part_info(args: &RenderArgs, scene: &Scene, task: &Task, label: String) -> anyhow::Result<PartInfo> {
    let s = &scene.settings;
    let tile_size = RenderOptions::default().tile_size;
    Ok(PartInfo {
        scene_hash: farm::scene_hash(&label, scene)?,
        scene: label,
        settings: farm::settings_line(scene, !args.no_packets, args.up),
        camera: camera_label(scene),
        width: s.width,
        height: s.height,
        tile_size,
        part: task.part,
        parts: task.parts,
        version: env!("CARGO_PKG_VERSION").to_string(),
        backend: snell::integrator::accel_options(s).backend.to_string(),
        done: vec![false; TileGrid::new(s.width, s.height, tile_size).len()],
    })
}

/// The tiles a render starts from (none, or a checkpoint's) and its description.
struct Base {
    film: Film,
    info: PartInfo,
}

impl Base {
    /// This base with the tiles `done` of `film` added.
    fn with(&self, film: &Film, done: &[bool]) -> (Film, PartInfo) {
        let mut film = film.clone();
        let grid = self.info.grid();
        film::parts::copy_tiles(&mut film, &self.film, &grid, &self.info.done);
        let mut info = self.info.clone();
        for (d, new) in info.done.iter_mut().zip(done) {
            *d |= *new;
        }
        (film, info)
    }
}

/// Renders the tiles of the part that `base` lacks, checkpointing to `partial`, and
/// prints the render's report; `None` when nothing was missing.
fn render_missing(
    args: &RenderArgs,
    scene: &Scene,
    base: &Arc<Base>,
    partial: &std::path::Path,
) -> anyhow::Result<Option<snell::Render>> {
    let todo: Vec<bool> = base.info.wanted().iter().zip(&base.info.done).map(|(w, d)| *w && !*d).collect();
    if !todo.contains(&true) {
        return Ok(None);
    }
    let cancel = on_signals()?;
    let bar = std::io::stderr().is_terminal().then(progress_bar);
    let checkpoint = (args.checkpoint > 0).then(|| {
        let (base, path) = (Arc::clone(base), partial.to_path_buf());
        integrator::Checkpoint {
            every: std::time::Duration::from_secs(args.checkpoint),
            save: Arc::new(move |film: &Film, done: &[bool]| {
                let (film, info) = base.with(film, done);
                if let Err(e) = film::parts::write_part(&film, &info, &path) {
                    eprintln!("warning: checkpoint: {e}");
                }
            }),
        }
    });
    let options = RenderOptions {
        progress: bar.as_ref().map(|(_, p)| Arc::clone(p)),
        cancel: Some(cancel),
        camera_packets: !args.no_packets,
        by_level: !args.depth_first,
        tiles: Some(todo.into()),
        checkpoint,
        ..RenderOptions::default()
    };
    let render = snell::render(scene, &options);
    if let Some((bar, _)) = bar {
        bar.finish_and_clear();
    }
    let render = render?;
    crate::warn(&render.warnings);
    let s = &scene.settings;
    say(&format!(
        "{}×{}, {} spp, {} ({} primitives)\n{}\n",
        s.width, s.height, s.spp, render.accel.backend, render.accel.primitives, render.stats
    ))?;
    Ok(Some(render))
}

/// The scene `args` name: a built-in one when no file has its name, else the file's
/// (its warnings printed), loaded within the memory limit the render will have.
fn scene(args: &RenderArgs) -> anyhow::Result<Scene> {
    if !args.scene.exists()
        && let Some(scene) = args.scene.to_str().and_then(builtin::by_name)
    {
        if let Some(up) = args.up {
            anyhow::bail!("--up {up}: the built-in scene '{}' is Y-up already", args.scene.display());
        }
        return Ok(scene);
    }
    let options = LoadOptions { memory_limit: args.settings.memory_limit, up: args.up };
    crate::load(&args.scene, &options)
}

/// Ctrl-C, SIGTERM (a scheduler's time limit) and SIGUSR1 (Slurm's `--signal`) stop the
/// render at tile granularity (the flag returned is its [`RenderOptions::cancel`]), and
/// the tiles done are kept; a second Ctrl-C or SIGTERM exits at once.
fn on_signals() -> anyhow::Result<Arc<AtomicBool>> {
    use anyhow::Context;
    use signal_hook::consts::{SIGINT, SIGTERM, SIGUSR1};
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGUSR1])
        .context("cannot install the signal handlers")?;
    std::thread::spawn(move || {
        for signal in signals.forever() {
            let name = match signal {
                SIGINT => "interrupted",
                SIGTERM => "terminated (SIGTERM)",
                _ => "asked to stop (SIGUSR1)",
            };
            if flag.swap(true, Ordering::SeqCst) && signal != SIGUSR1 {
                // Quitting in the middle of writing the image leaves no temporary file.
                film::output::abandon_writes();
                std::process::exit(if signal == SIGINT { 130 } else { 143 });
            }
            eprintln!("\nsnell: {name}: finishing the tiles in progress to keep them (Ctrl-C again to quit)");
        }
    });
    Ok(cancel)
}

/// Writes a report to standard output. A closed pipe (`snell render ... | head -1`) is
/// no reason not to write the image: it is ignored here.
fn say(text: &str) -> anyhow::Result<()> {
    match crate::print_stdout(text) {
        Err(e) if crate::is_broken_pipe(&e) => Ok(()),
        other => other,
    }
}

/// A progress bar on stderr with the time taken and an ETA, and the render callback that
/// moves it.
fn progress_bar() -> (indicatif::ProgressBar, integrator::Progress) {
    let bar = indicatif::ProgressBar::new(0);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{wide_bar}] {pos}/{len} tiles, ETA {eta}")
    {
        bar.set_style(style);
    }
    let shown = bar.clone();
    let progress: integrator::Progress = Arc::new(move |done, total| {
        shown.set_length(total);
        shown.set_position(done);
    });
    (bar, progress)
}
