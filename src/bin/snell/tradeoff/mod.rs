//! `snell tradeoff`: what each quality knob costs in time and buys in accuracy.
//!
//! For each scene, every knob is swept alone, all other settings held at the
//! reference's, and each render is compared with a reference render made by this same
//! program ([`snell::film::metrics`]: RMSE and relative MSE of linear radiance, mean
//! ꟻLIP, fraction of pixels with visible error).
//!
//! The reference: max depth 16, exact Fresnel, the robust offset, throughput cutoff 0,
//! 64 wavelengths on dispersive or iridescent scenes (RGB on others, where `auto` renders RGB),
//! each light's own sample count (the light knob's converged reference: 16),
//! Embree at medium quality with its robust flag (our BVH with default options in a
//! build without Embree), at `--spp` samples per pixel. Renders are deterministic per
//! pixel, so a knob's render and the reference share their samples and the difference
//! is the knob's alone. The spp, spectral and dispersion knobs change the sampling
//! itself (the wavelengths of a sample depend on N), so their noise does not cancel:
//! they are compared with a converged reference at `--reference-spp` (64 wavelengths
//! split per wavelength at dispersive refractions, for the spectral and dispersion
//! knobs; the base render keeps the hero). At the same spp, a 32-wavelength render had shared half its
//! wavelengths with the 64-wavelength reference and looked closer than 16 for that
//! reason alone.
//!
//! Times: for the Embree and BVH knobs, build plus render (the structure changes), for
//! the others render only (the structure is built once and shared). Each setting runs
//! `--reps` times, each right after a render of the base (the reference's settings at
//! `--spp`); its time ratio is the median of the pairs' ratios, so that the load of a
//! shared machine cancels, and its time the median of its own runs. Output in `--out`: `KNOB.csv` and `KNOB.svg` (mean ꟻLIP against
//! time relative to the reference, one series per scene) for each knob, and
//! `summary.md`, which names per scene and knob the cheapest setting (lowest ×t) within
//! `--budget`.

mod far;
mod report;
mod sweep;

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use snell::accel::bvh::BvhOptions;
use snell::accel::{AccelOptions, Backend, BuildQuality};
use snell::film::metrics::ImageError;
use snell::integrator;
use snell::scene::settings::{AcneMethod, DispersionMode, FresnelModel, SpectralMode};
use snell::scene::{RenderSettings, Scene, builtin};

#[derive(clap::Args)]
pub struct TradeoffArgs {
    /// Scene files (.toml, .gltf, .glb, .obj), `showcase`, or `showcase-far` (the
    /// showcase moved 10⁴ units from the origin along each axis, its positions rounded
    /// to f32 there, rendered camera-relative). Default:
    /// showcase (all knobs but spectral and light), showcase-far (acne), showcase-area
    /// (light), scenes/glass-dragon.toml
    /// (Fresnel, depth, cutoff, Embree, BVH, at 2/5 of the width and 1/4 of the spp;
    /// skipped when its mesh is missing), scenes/prism.toml (spectral, Fresnel, depth),
    /// the dispersive gem and sphere (dispersion) and scenes/iridescence.toml (spectral).
    scenes: Vec<String>,
    /// Output folder (created if missing).
    #[arg(long, default_value = "tradeoff")]
    out: PathBuf,
    /// Image width; the height keeps the scene's aspect ratio.
    #[arg(long, default_value_t = 160)]
    width: u32,
    /// Samples per pixel of every render but the spp sweep's.
    #[arg(long, default_value_t = 16)]
    spp: u32,
    /// Samples per pixel of the spp and spectral sweeps' reference.
    #[arg(long, default_value_t = 256)]
    reference_spp: u32,
    /// Error budget: comma-separated METRIC=MAX, all of which a setting must meet
    /// (metrics: rmse, relmse, flip (mean ꟻLIP), visible (fraction of pixels)).
    #[arg(long, default_value = "flip=0.01,visible=0.01", value_parser = parse_budget)]
    budget: Budget,
    /// Knobs to sweep, comma-separated (default: all that apply).
    #[arg(long, value_delimiter = ',', value_enum)]
    knobs: Vec<Knob>,
    /// Timed runs per setting, each right after a run of the base render; medians are
    /// reported.
    #[arg(long, default_value_t = 3)]
    reps: usize,
    /// Render threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Also write every render and reference as PNG to `--out` (SCENE-KNOB-SETTING.png).
    #[arg(long)]
    images: bool,
    /// Instead of the knobs: the scenes (default: the showcase and the glass dragon)
    /// moved 10² to 10⁷ from the origin, held exactly or rounded to f32, rendered
    /// camera-relative or in world coordinates, with the robust offset and ε from 10⁻¹
    /// to 10⁻⁷, each against the scene at the origin; writes far.csv and far.md.
    #[arg(long)]
    far: bool,
}

/// A quality knob.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Knob {
    /// RGB or N wavelengths per sample (dispersive or iridescent scenes only).
    Spectral,
    /// Hero or split dispersion, crossed with N and spp (dispersive scenes only).
    Dispersion,
    /// Exact Fresnel or Schlick's approximation.
    Fresnel,
    /// Maximum recursion depth.
    Depth,
    /// Samples per pixel.
    Spp,
    /// Throughput cutoff.
    Cutoff,
    /// Robust offset or a fixed ε.
    Acne,
    /// Embree build quality and robust flag.
    Embree,
    /// Our BVH's build parameters.
    Bvh,
    /// Shadow rays per shading point of area lights and a lighting environment
    /// (`light_samples`; scenes with such lights only).
    Light,
}

/// Light samples per shading point of the light knob's converged reference.
const LIGHT_REFERENCE_SAMPLES: u32 = 16;

impl Knob {
    const ALL: [Knob; 10] = [
        Knob::Spectral,
        Knob::Dispersion,
        Knob::Fresnel,
        Knob::Depth,
        Knob::Spp,
        Knob::Cutoff,
        Knob::Acne,
        Knob::Embree,
        Knob::Bvh,
        Knob::Light,
    ];

    fn name(self) -> &'static str {
        match self {
            Knob::Spectral => "spectral",
            Knob::Dispersion => "dispersion",
            Knob::Fresnel => "fresnel",
            Knob::Depth => "depth",
            Knob::Spp => "spp",
            Knob::Cutoff => "cutoff",
            Knob::Acne => "acne",
            Knob::Embree => "embree",
            Knob::Bvh => "bvh",
            Knob::Light => "light",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Knob::Spectral => "Spectral samples (wavelengths per camera sample)",
            Knob::Dispersion => "Dispersion: hero or split, by wavelengths N and samples per pixel",
            Knob::Fresnel => "Fresnel equations",
            Knob::Depth => "Maximum recursion depth",
            Knob::Spp => "Samples per pixel",
            Knob::Cutoff => "Throughput cutoff",
            Knob::Acne => "Shadow-acne avoidance",
            Knob::Embree => "Embree build quality and robust flag",
            Knob::Bvh => "BVH build parameters",
            Knob::Light => "Light samples per shading point (area lights, lighting environment)",
        }
    }

    /// Knobs that change how pixels are sampled, so that their noise does not cancel
    /// against a reference at the same spp: compared with a converged reference.
    fn converges(self) -> bool {
        matches!(self, Knob::Spp | Knob::Spectral | Knob::Dispersion | Knob::Light)
    }

    /// Knobs that only scenes with spectral materials (dispersive or iridescent) have.
    fn needs_dispersion(self) -> bool {
        matches!(self, Knob::Spectral | Knob::Dispersion)
    }

    /// Knobs that change the acceleration structure: timed with its build.
    fn rebuilds(self) -> bool {
        matches!(self, Knob::Embree | Knob::Bvh)
    }
}

/// The most error a setting may have, per metric (`None`: no limit).
#[derive(Clone, Debug, Default)]
struct Budget {
    rmse: Option<f64>,
    rel_mse: Option<f64>,
    flip: Option<f64>,
    visible: Option<f64>,
}

impl Budget {
    fn admits(&self, e: &ImageError) -> bool {
        let ok = |limit: Option<f64>, value: f64| limit.is_none_or(|l| value <= l);
        ok(self.rmse, e.rmse)
            && ok(self.rel_mse, e.rel_mse)
            && ok(self.flip, e.flip_mean)
            && ok(self.visible, e.visible_fraction)
    }
}

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts: Vec<String> = [
            ("RMSE", self.rmse),
            ("relMSE", self.rel_mse),
            ("mean ꟻLIP", self.flip),
            ("visible-error pixels", self.visible.map(|v| v * 100.0)),
        ]
        .iter()
        .filter_map(|(n, v)| {
            v.map(|v| if *n == "visible-error pixels" { format!("{n} ≤ {v}%") } else { format!("{n} ≤ {v}") })
        })
        .collect();
        if parts.is_empty() { f.write_str("none") } else { f.write_str(&parts.join(", ")) }
    }
}

fn parse_budget(s: &str) -> Result<Budget, String> {
    let mut b = Budget::default();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (name, value) =
            part.split_once('=').ok_or_else(|| format!("'{part}': expected METRIC=MAX, e.g. flip=0.01"))?;
        let value: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| *v >= 0.0 && v.is_finite())
            .ok_or_else(|| format!("'{part}': the limit must be a finite number ≥ 0"))?;
        let slot = match name.trim() {
            "rmse" => &mut b.rmse,
            "relmse" => &mut b.rel_mse,
            "flip" => &mut b.flip,
            "visible" => &mut b.visible,
            other => return Err(format!("'{other}' is not a metric (expected rmse, relmse, flip or visible)")),
        };
        *slot = Some(value);
    }
    Ok(b)
}

/// A scene to sweep and the knobs to sweep on it.
struct Job {
    name: String,
    scene: Scene,
    knobs: Vec<Knob>,
    /// The scene the references are rendered from, when not `scene` itself
    /// (`showcase-far` is compared with the showcase at the origin).
    reference_scene: Option<Scene>,
    /// Image width and samples per pixel of the base render.
    width: u32,
    spp: u32,
}

/// One setting of a knob: the settings and structure to render with.
struct Variant {
    label: String,
    settings: RenderSettings,
    accel: AccelOptions,
}

/// One row of a knob's CSV.
struct Row {
    scene: String,
    knob: Knob,
    setting: String,
    reference: bool,
    build_s: f64,
    render_s: f64,
    time_s: f64,
    /// `time_s` over the knob's reference time on the same scene.
    time_ratio: f64,
    rays: u64,
    error: ImageError,
}

pub fn run(args: &TradeoffArgs) -> anyhow::Result<()> {
    if args.width == 0 || args.spp == 0 || args.reference_spp == 0 || args.reps == 0 {
        bail!("--width, --spp, --reference-spp and --reps must be at least 1");
    }
    if args.far {
        let names = if args.scenes.is_empty() {
            let mut v = vec!["showcase".to_string()];
            if dragon_present() {
                v.push("scenes/glass-dragon.toml".into());
            } else {
                eprintln!("snell: tradeoff --far: skipping the glass dragon: its mesh is not in $SNELL_ASSETS");
            }
            v
        } else {
            args.scenes.clone()
        };
        let scenes = names.iter().map(|n| Ok((n.clone(), load(n)?))).collect::<anyhow::Result<Vec<_>>>()?;
        let summary = far::run(&scenes, args)?;
        return crate::print_stdout(&format!("{summary}\nwrote {}\n", args.out.display()));
    }
    let jobs = jobs(args)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut rows = Vec::new();
    for job in &jobs {
        rows.extend(sweep::sweep(job, args)?);
    }
    let summary = report::write(&jobs, &rows, args)?;
    crate::print_stdout(&format!("{summary}\nwrote {}\n", args.out.display()))
}

/// The scenes to sweep, with their knobs.
fn jobs(args: &TradeoffArgs) -> anyhow::Result<Vec<Job>> {
    let filter = |knobs: &[Knob]| -> Vec<Knob> {
        knobs.iter().copied().filter(|k| args.knobs.is_empty() || args.knobs.contains(k)).collect()
    };
    let all_but_spectral: Vec<Knob> = Knob::ALL.into_iter().filter(|&k| !k.needs_dispersion()).collect();
    let mut jobs = Vec::new();
    if args.scenes.is_empty() {
        let plan: [(&str, Vec<Knob>); 8] = [
            ("showcase", all_but_spectral.iter().copied().filter(|&k| k != Knob::Light).collect()),
            ("showcase-area", vec![Knob::Light]),
            ("showcase-far", vec![Knob::Acne]),
            ("scenes/glass-dragon.toml", vec![Knob::Fresnel, Knob::Depth, Knob::Cutoff, Knob::Embree, Knob::Bvh]),
            ("scenes/prism.toml", vec![Knob::Spectral, Knob::Dispersion, Knob::Fresnel, Knob::Depth]),
            ("scenes/dispersive-gem.toml", vec![Knob::Dispersion]),
            ("scenes/dispersive-sphere.toml", vec![Knob::Dispersion]),
            ("scenes/iridescence.toml", vec![Knob::Spectral]),
        ];
        for (name, knobs) in plan {
            let knobs = filter(&knobs);
            if knobs.is_empty() {
                continue;
            }
            if name.contains("glass-dragon") && !dragon_present() {
                eprintln!("snell: tradeoff: skipping {name}: the dragon mesh is not in $SNELL_ASSETS");
                continue;
            }
            let mut job = job(name, knobs, args)?;
            if name.contains("glass-dragon") {
                // 871k triangles of glass, depth 16 and no cutoff: tens of rays per
                // sample; a smaller image keeps the default run to minutes.
                (job.width, job.spp) = ((args.width * 2 / 5).max(1), (args.spp / 4).max(1));
            }
            jobs.push(job);
        }
    } else {
        for name in &args.scenes {
            jobs.push(job(name, filter(&Knob::ALL), args)?);
        }
    }
    Ok(jobs)
}

fn job(name: &str, knobs: Vec<Knob>, args: &TradeoffArgs) -> anyhow::Result<Job> {
    let far = name == "showcase-far" && !Path::new(name).exists();
    let reference_scene = far.then(builtin::showcase);
    // The structure is built once over the job's scene and shared, so the scene is
    // rebased here as a render would rebase it. `showcase-far` is measured as f32
    // input in world coordinates (rounded at 10⁴, then rendered camera-relative): the
    // exact placement renders as the showcase does (`--far` sweeps both).
    let mut scene = if far { builtin::baked(builtin::showcase(), glam::DVec3::splat(1e4)) } else { load(name)? };
    scene.camera_relative();
    Ok(Job { name: name.into(), scene, knobs, reference_scene, width: args.width, spp: args.spp })
}

fn dragon_present() -> bool {
    let dir = std::env::var_os("SNELL_ASSETS").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("../shared/assets"));
    dir.join("meshes/stanford_dragon_vrip.glb").is_file()
}

fn load(name: &str) -> anyhow::Result<Scene> {
    if !Path::new(name).exists()
        && let Some(scene) = builtin::by_name(name)
    {
        return Ok(scene);
    }
    // The default scenes live in the repository: found from its root or, when run
    // elsewhere, from the source tree.
    let mut path = PathBuf::from(name);
    if !path.exists() {
        let in_tree = Path::new(env!("CARGO_MANIFEST_DIR")).join(name);
        if in_tree.exists() {
            path = in_tree;
        }
    }
    crate::load(&path, &Default::default())
}

/// True when `auto` renders the scene spectrally (a dispersive or iridescent material).
fn dispersive(scene: &Scene) -> bool {
    let mut s = scene.clone();
    s.settings.spectral = SpectralMode::Auto;
    integrator::transport(&s).0 > 0
}

/// The reference's settings and structure for `scene` at `args`' size and spp.
fn reference(scene: &Scene, args: &TradeoffArgs, width: u32, spp: u32) -> (RenderSettings, AccelOptions) {
    let mut s = scene.settings.clone();
    let aspect = f64::from(s.height) / f64::from(s.width);
    s.width = width;
    s.height = ((f64::from(width) * aspect).round() as u32).max(1);
    s.spp = spp;
    s.max_depth = 16;
    s.fresnel = FresnelModel::Exact;
    s.acne = AcneMethod::Robust;
    s.throughput_cutoff = 0.0;
    s.spectral = if dispersive(scene) { SpectralMode::Wavelengths(64) } else { SpectralMode::Rgb };
    // Hero: the base render, timed against every setting, stays cheap; the converged
    // references of the sampling knobs split ([`converged`]).
    s.dispersion = DispersionMode::Hero;
    s.threads = args.threads;
    let backend = Backend::default_for_build();
    s.accel = Some(backend);
    s.quality = BuildQuality::Medium;
    let a = AccelOptions { backend, quality: BuildQuality::Medium, robust: true, ..AccelOptions::default() };
    (s, a)
}

/// The dispersion knob's settings: hero and split, each with 4 to 64 wavelengths at
/// 4 to 36 spp ("split 16 @9").
fn dispersion_variants(base: &RenderSettings, accel: &AccelOptions) -> Vec<Variant> {
    let mut v = Vec::new();
    for mode in [DispersionMode::Hero, DispersionMode::Split] {
        for n in [4, 8, 16, 32, 64] {
            for spp in [4, 9, 16, 36] {
                let settings =
                    RenderSettings { dispersion: mode, spectral: SpectralMode::Wavelengths(n), spp, ..base.clone() };
                v.push(Variant { label: format!("{mode} {n} @{spp}"), settings, accel: accel.clone() });
            }
        }
    }
    v
}

/// The converged reference of a knob that changes the sampling ([`Knob::converges`]):
/// the base's settings at `spp`, dispersive refractions split per wavelength.
fn converged(base: &RenderSettings, spp: u32) -> RenderSettings {
    RenderSettings { spp, dispersion: DispersionMode::Split, ..base.clone() }
}

/// The settings of `knob`, the reference's first when it is one of them.
fn variants(knob: Knob, base: &RenderSettings, base_accel: &AccelOptions) -> Vec<Variant> {
    let with = |label: String, f: &dyn Fn(&mut RenderSettings, &mut AccelOptions)| {
        let (mut settings, mut accel) = (base.clone(), base_accel.clone());
        f(&mut settings, &mut accel);
        Variant { label, settings, accel }
    };
    match knob {
        Knob::Spectral => {
            let mut v = vec![with("rgb".into(), &|s, _| s.spectral = SpectralMode::Rgb)];
            for n in [4, 8, 16, 32, 64] {
                v.push(with(n.to_string(), &|s, _| s.spectral = SpectralMode::Wavelengths(n)));
            }
            v
        }
        Knob::Dispersion => dispersion_variants(base, base_accel),
        Knob::Light => {
            let mut v = vec![with("scene".into(), &|s, _| s.light_samples = None)];
            for n in [1, 2, 4, 8, 16, 32] {
                v.push(with(n.to_string(), &|s, _| s.light_samples = Some(n)));
            }
            v
        }
        Knob::Fresnel => vec![
            with("exact".into(), &|s, _| s.fresnel = FresnelModel::Exact),
            with("schlick".into(), &|s, _| s.fresnel = FresnelModel::Schlick),
        ],
        Knob::Depth => {
            [1, 2, 3, 4, 6, 8, 12, 16].into_iter().map(|d| with(d.to_string(), &|s, _| s.max_depth = d)).collect()
        }
        Knob::Spp => [1, 4, 9, 16, 36, 64].into_iter().map(|n| with(n.to_string(), &|s, _| s.spp = n)).collect(),
        Knob::Cutoff => [0.0, 1e-4, 1e-3, 1e-2, 3e-2, 1e-1]
            .into_iter()
            .map(|c| with(format!("{c:e}"), &|s, _| s.throughput_cutoff = c))
            .collect(),
        Knob::Acne => {
            let mut v = vec![with("robust".into(), &|s, _| s.acne = AcneMethod::Robust)];
            for e in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7] {
                v.push(with(format!("ε={e:e}"), &|s, _| s.acne = AcneMethod::Epsilon(e)));
            }
            v
        }
        Knob::Embree => {
            let mut v = Vec::new();
            for q in [BuildQuality::Low, BuildQuality::Medium, BuildQuality::High] {
                for robust in [true, false] {
                    let label = format!("{q}{}", if robust { " robust" } else { "" });
                    v.push(with(label, &|s, a| {
                        (s.accel, s.quality) = (Some(Backend::Embree), q);
                        (a.backend, a.quality, a.robust) = (Backend::Embree, q, robust);
                    }));
                }
            }
            v
        }
        Knob::Bvh => {
            let d = BvhOptions::default();
            let mut options: Vec<BvhOptions> =
                [4, 8, 16, 32].into_iter().map(|bins| BvhOptions { bins, ..d.clone() }).collect();
            for leaf in [1, 2, 8, 16] {
                options.push(BvhOptions { max_leaf_size: leaf, ..d.clone() });
            }
            options.sort_by_key(|o| (o.max_leaf_size, o.bins));
            options.dedup();
            options
                .into_iter()
                .map(|o| {
                    let label = format!("bins {} leaf {}", o.bins, o.max_leaf_size);
                    with(label, &|s, a| {
                        s.accel = Some(Backend::Bvh);
                        (a.backend, a.bvh) = (Backend::Bvh, o.clone());
                    })
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_parse_and_admit() {
        let b = parse_budget("flip=0.01, visible=0.02").unwrap();
        let e = |flip, visible| ImageError { rmse: 9.0, rel_mse: 9.0, flip_mean: flip, visible_fraction: visible };
        assert!(b.admits(&e(0.01, 0.02)));
        assert!(!b.admits(&e(0.011, 0.0)));
        assert!(!b.admits(&e(0.0, 0.03)));
        assert!(parse_budget("flip").unwrap_err().contains("METRIC=MAX"));
        assert!(parse_budget("psnr=3").unwrap_err().contains("'psnr'"));
        assert!(parse_budget("rmse=-1").unwrap_err().contains("≥ 0"));
    }

    #[test]
    fn the_reference_is_one_setting_of_each_knob_of_its_backend() {
        let base = RenderSettings {
            spp: 16,
            max_depth: 16,
            throughput_cutoff: 0.0,
            spectral: SpectralMode::Wavelengths(64),
            dispersion: DispersionMode::Hero,
            accel: Some(Backend::default_for_build()),
            ..RenderSettings::default()
        };
        let accel = AccelOptions::default();
        for knob in Knob::ALL {
            let v = variants(knob, &base, &accel);
            let same = v.iter().filter(|v| v.settings == base && v.accel == accel).count();
            let expected = match knob {
                // Without Embree, the reference is the BVH with default options.
                Knob::Bvh => usize::from(!cfg!(feature = "embree")),
                Knob::Embree => usize::from(cfg!(feature = "embree")),
                _ => 1,
            };
            assert!(v.len() >= 2, "{knob:?}");
            assert_eq!(same, expected, "{knob:?}");
        }
    }
}
