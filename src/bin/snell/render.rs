//! `snell render`: a scene file or model to an image, the flags over the scene's
//! settings, with a progress bar and Ctrl-C writing the tiles done.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use snell::color::Rgb;
use snell::film::{self, ImageFormat};
use snell::scene::builtin;
use snell::scene::settings::{
    AcneMethod, Backend, BuildQuality, CameraRelative, DispersionMode, FresnelModel, Overrides, SpectralMode,
};
use snell::shading::environment::{Environment, EnvironmentSource};
use snell::{LoadOptions, RenderOptions, Scene, integrator};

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
            up: None,
            environment: None,
            environment_light: None,
            settings: SettingsArgs::default(),
        }
    }
}

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    // Refuse a bad output before any work: its format, and whether its folder takes a
    // file (made and removed at once), so a read-only place fails now, not after the render.
    ImageFormat::from_path(&args.output)?;
    film::output::check_writable(&args.output)?;
    let mut scene = scene(args)?;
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
        snell::scene::defaults::relight(&mut scene);
    }
    scene.settings.apply(&args.settings.overrides());
    scene.settings.check()?;
    // A scene f32 cannot render is named in the user's coordinates, before rebasing;
    // rebased in place, the scene is not copied by the render.
    snell::integrator::extent::check_scene(&scene)?;
    scene.camera_relative();
    let cancel = on_interrupt()?;
    let bar = std::io::stderr().is_terminal().then(progress_bar);
    let options = RenderOptions {
        progress: bar.as_ref().map(|(_, p)| Arc::clone(p)),
        cancel: Some(cancel),
        camera_packets: !args.no_packets,
        ..RenderOptions::default()
    };
    let render = snell::render(&scene, &options);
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
    if render.is_complete() {
        render.film.write(&args.output)?;
        say(&format!("wrote {}\n", args.output.display()))
    } else {
        let partial = film::partial_path(&args.output);
        render.film.write(&partial)?;
        anyhow::bail!(
            "interrupted after {}/{} tiles; wrote the tiles done to {} (the rest are black)",
            render.stats.tiles_done,
            render.stats.tiles_total,
            partial.display()
        )
    }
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

/// Ctrl-C stops the render at tile granularity (the flag returned is its
/// [`RenderOptions::cancel`]); a second Ctrl-C exits at once.
fn on_interrupt() -> anyhow::Result<Arc<AtomicBool>> {
    use anyhow::Context;
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            // Quitting in the middle of writing the image leaves no temporary file.
            film::output::abandon_writes();
            std::process::exit(130);
        }
        eprintln!("\nsnell: interrupted: finishing the tiles in progress (Ctrl-C again to quit)");
    })
    .context("cannot install the Ctrl-C handler")?;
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
