//! Running a job's sweep: the shared structure and the references, then every setting
//! of every knob, timed in pairs with the base render and compared with its reference.

use snell::accel::{self, Accel, AccelOptions, Backend};
use snell::film::{Film, metrics};
use snell::integrator::{self, RenderOptions};
use snell::scene::{RenderSettings, Scene};

use super::{
    Job, Knob, LIGHT_REFERENCE_SAMPLES, Row, TradeoffArgs, Variant, converged, dispersive, reference, report, variants,
};

/// Sweeps every knob of `job`. Each setting's time is measured in `--reps` pairs with
/// the base render (the reference's settings at `--spp`), run back to back, and its
/// ratio to the base is the median of the pairs' ratios: the machine's load cancels.
pub(super) fn sweep(job: &Job, args: &TradeoffArgs) -> anyhow::Result<Vec<Row>> {
    let mut sweep = Sweep::new(job, args)?;
    let mut rows = Vec::new();
    for &knob in &job.knobs {
        if sweep.skips(knob) {
            continue;
        }
        // The spp, spectral and dispersion sweeps change how pixels are sampled, so their
        // noise does not cancel against a reference at the same spp: they are measured
        // against a converged one, at `--reference-spp` (64 wavelengths, split).
        let converged = if knob.converges() {
            let mut settings = converged(&sweep.base, args.reference_spp);
            if knob == Knob::Light {
                // Converged in the light's samples too: 16 per shading point.
                settings.light_samples = Some(LIGHT_REFERENCE_SAMPLES);
            }
            let (scene, shared) = sweep.reference_scene();
            Some(render_once(scene, &settings, &sweep.base_accel, shared, false, &sweep.pool)?.1.film)
        } else {
            None
        };
        if args.images {
            let reference = converged.as_ref().unwrap_or(&sweep.base_film);
            report::write_image(args, &job.name, knob, "reference", reference)?;
        }
        for v in variants(knob, &sweep.base, &sweep.base_accel) {
            let row = sweep.measure(knob, v, converged.as_ref())?;
            let e = &row.error;
            eprintln!(
                "  {:<8} {:<18} {:>8.3} s  ×{:<6.3} mean ꟻLIP {:.5}  visible {:.3}%  RMSE {:.4}",
                knob.name(),
                row.setting,
                row.time_s,
                row.time_ratio,
                e.flip_mean,
                100.0 * e.visible_fraction,
                e.rmse
            );
            rows.push(row);
        }
    }
    Ok(rows)
}

/// A job being swept: the base render's settings and structure, the structure the
/// knobs that keep it share, the references' and the base render's timings so far.
struct Sweep<'a> {
    job: &'a Job,
    args: &'a TradeoffArgs,
    pool: rayon::ThreadPool,
    /// The reference's settings at `--spp`.
    base: RenderSettings,
    base_accel: AccelOptions,
    /// Built once with `base_accel` over the job's scene, and its build time.
    shared: Box<dyn Accel>,
    shared_build_s: f64,
    /// Built with `base_accel` over the job's `reference_scene`, when it has one.
    reference_accel: Option<Box<dyn Accel>>,
    /// The base render of the references' scene: every knob's reference but the
    /// spp and spectral sweeps'.
    base_film: Film,
    /// Times of the base render (shared structure) from every pair so far.
    base_times: Vec<f64>,
    base_rays: u64,
}

/// The `--reps` timed runs of one setting.
#[derive(Default)]
struct Timing {
    /// Per run: its time over that of the base render run just before it.
    ratios: Vec<f64>,
    times: Vec<f64>,
    builds: Vec<f64>,
    renders: Vec<f64>,
    /// The last run's render (`None` when the setting is the base's, timed before).
    last: Option<integrator::Render>,
}

impl<'a> Sweep<'a> {
    /// Builds the shared structures and renders the base image.
    fn new(job: &'a Job, args: &'a TradeoffArgs) -> anyhow::Result<Self> {
        let (base, base_accel) = reference(&job.scene, args, job.width, job.spp);
        base.check()?;
        eprintln!(
            "snell: tradeoff: {}: {}×{}, reference at {} spp ({} for the spp sweep), {}",
            job.name, base.width, base.height, base.spp, args.reference_spp, base_accel.backend
        );
        let pool = accel::thread_pool(base.threads)?;
        let start = std::time::Instant::now();
        let shared = pool.install(|| accel::build_instanced(&job.scene.shapes, &job.scene.instances, &base_accel))?;
        let shared_build_s = start.elapsed().as_secs_f64();
        // The references come from `reference_scene` when there is one, on its own structure.
        let reference_accel = match &job.reference_scene {
            Some(scene) => Some(pool.install(|| accel::build_instanced(&scene.shapes, &scene.instances, &base_accel))?),
            None => None,
        };
        let (scene, on): (&Scene, &dyn Accel) = match (&job.reference_scene, &reference_accel) {
            (Some(scene), Some(accel)) => (scene, accel.as_ref()),
            _ => (&job.scene, shared.as_ref()),
        };
        let base_film = render_once(scene, &base, &base_accel, (&base_accel, on), false, &pool)?.1.film;
        Ok(Sweep {
            job,
            args,
            pool,
            base,
            base_accel,
            shared,
            shared_build_s,
            reference_accel,
            base_film,
            base_times: Vec::new(),
            base_rays: 0,
        })
    }

    /// The shared structure, with the options it was built with.
    fn shared(&self) -> (&AccelOptions, &dyn Accel) {
        (&self.base_accel, self.shared.as_ref())
    }

    /// The scene the references are rendered from, and its shared structure.
    fn reference_scene(&self) -> (&'a Scene, (&AccelOptions, &dyn Accel)) {
        match (&self.job.reference_scene, &self.reference_accel) {
            (Some(scene), Some(accel)) => (scene, (&self.base_accel, accel.as_ref())),
            _ => (&self.job.scene, self.shared()),
        }
    }

    /// True (after saying why) when `knob` does not apply to the job or this build.
    fn skips(&self, knob: Knob) -> bool {
        let name = &self.job.name;
        if knob.needs_dispersion() && !dispersive(&self.job.scene) {
            eprintln!(
                "snell: tradeoff: {name}: no dispersive or iridescent material, so no {} sweep (auto renders RGB)",
                knob.name()
            );
            return true;
        }
        if knob == Knob::Dispersion && !self.job.scene.materials.iter().any(|m| m.model.is_dispersive()) {
            eprintln!("snell: tradeoff: {name}: no dispersive material, so no dispersion sweep");
            return true;
        }
        let scene = &self.job.scene;
        let sampled = scene.lights.iter().any(|l| l.as_area().is_some())
            || scene.environment.as_ref().is_some_and(|e| e.light.is_some());
        if knob == Knob::Light && !sampled {
            eprintln!("snell: tradeoff: {name}: no area light and no lighting environment, so no light sweep");
            return true;
        }
        if knob == Knob::Embree && !Backend::available().contains(&Backend::Embree) {
            eprintln!("snell: tradeoff: {name}: Embree is not built in, so no Embree sweep");
            return true;
        }
        false
    }

    /// Times setting `v` of `knob` and compares its image with the knob's reference:
    /// `converged` when given, else the base render.
    fn measure(&mut self, knob: Knob, v: Variant, converged: Option<&Film>) -> anyhow::Result<Row> {
        let is_base = v.settings == self.base && v.accel == self.base_accel;
        let mut timing = self.time(&v, is_base, knob.rebuilds())?;
        let reference = converged.unwrap_or(&self.base_film);
        let (film, rays) = match &timing.last {
            Some(r) => (&r.film, r.stats.total_rays()),
            None => (&self.base_film, self.base_rays),
        };
        let error = metrics::compare(film, reference)?;
        if self.args.images {
            report::write_image(self.args, &self.job.name, knob, &v.label, film)?;
        }
        Ok(Row {
            scene: self.job.name.clone(),
            knob,
            setting: v.label,
            reference: self.job.reference_scene.is_none() && is_base && !knob.converges(),
            build_s: median(&mut timing.builds),
            render_s: median(&mut timing.renders),
            time_s: median(&mut timing.times),
            time_ratio: median(&mut timing.ratios),
            rays,
            error,
        })
    }

    /// `--reps` pairs of a base render and a render of `v` (the base render alone when
    /// `v` is the base), with the structure built and timed each time when `rebuild`.
    fn time(&mut self, v: &Variant, is_base: bool, rebuild: bool) -> anyhow::Result<Timing> {
        let mut t = Timing::default();
        if is_base && !rebuild && !self.base_times.is_empty() {
            // Already timed in the pairs; the image is the same (renders are deterministic).
            t.times.push(median(&mut self.base_times.clone()));
            t.ratios.push(1.0);
            t.renders.push(t.times[0]);
            t.builds.push(self.shared_build_s);
            return Ok(t);
        }
        let scene = &self.job.scene;
        for _ in 0..self.args.reps {
            let (b0, r0) = render_once(scene, &self.base, &self.base_accel, self.shared(), rebuild, &self.pool)?;
            let t0 = b0 + r0.stats.render_seconds;
            self.base_rays = r0.stats.total_rays();
            if !rebuild {
                self.base_times.push(t0);
            }
            let (b, r) = if is_base {
                (b0, r0)
            } else {
                render_once(scene, &v.settings, &v.accel, self.shared(), rebuild, &self.pool)?
            };
            let seconds = b + r.stats.render_seconds;
            t.ratios.push(seconds / t0);
            t.times.push(seconds);
            t.builds.push(if rebuild { b } else { self.shared_build_s });
            t.renders.push(r.stats.render_seconds);
            t.last = Some(r);
        }
        Ok(t)
    }
}

/// One render of `scene` with `settings`: on `shared` when `accel_options` are its
/// options and `rebuild` is false, else on a structure built for it (and timed).
/// Returns the build's seconds (0 on the shared structure) and the render.
fn render_once(
    scene: &Scene,
    settings: &RenderSettings,
    accel_options: &AccelOptions,
    shared: (&AccelOptions, &dyn Accel),
    rebuild: bool,
    pool: &rayon::ThreadPool,
) -> anyhow::Result<(f64, integrator::Render)> {
    let mut scene = scene.clone();
    scene.settings = settings.clone();
    let options = RenderOptions::default();
    if accel_options == shared.0 && !rebuild {
        return Ok((0.0, integrator::render_with(&scene, shared.1, &options)?));
    }
    let start = std::time::Instant::now();
    let built = pool.install(|| accel::build_instanced(&scene.shapes, &scene.instances, accel_options))?;
    let build_s = start.elapsed().as_secs_f64();
    Ok((build_s, integrator::render_with(&scene, built.as_ref(), &options)?))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
