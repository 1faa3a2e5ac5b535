//! `snell tradeoff --far`: numerical stability far from the origin.
//!
//! Each scene is moved by 10², 10⁴, 10⁶ and 10⁷ along x, y, z and the diagonal, and
//! rendered with the robust offset and with the lecture's ε from 10⁻¹ to 10⁻⁷, three
//! ways:
//!
//! * `placed` / camera-relative: the move held exactly (in f64, as the loaders hold a
//!   model placed by a transform or given in text), rendered as `snell render` does;
//! * `baked` / camera-relative: every position rounded to f32 at its new place (a mesh
//!   stored in world coordinates in a binary file), then rendered camera-relative;
//! * `baked` / world: the same rounded input rendered in world f32 coordinates
//!   (`camera_relative = "off"`), as snell did before it rebased scenes on the camera.
//!
//! Every render is compared with the same scene at the origin rendered with the robust
//! offset. Per render: mean ꟻLIP, the share of visibly wrong pixels (ꟻLIP ≥ 0.1), and
//! those split by sign into "acne" (darker than the reference: light lost to
//! self-shadowing or a surface hit again) and "leak" (brighter: light where an
//! occluder or a contact should stop it). Output: `far.csv` and `far.md` in `--out`.

use std::fmt::Write as _;

use anyhow::Context;
use glam::DVec3;

use snell::accel::{self, AccelOptions, Backend, BuildQuality};
use snell::film::{Film, metrics};
use snell::integrator::{self, RenderOptions};
use snell::scene::Scene;
use snell::scene::builtin::{baked, placed};
use snell::scene::settings::{AcneMethod, CameraRelative};

use super::TradeoffArgs;

/// Distances from the origin.
const OFFSETS: [f64; 4] = [1e2, 1e4, 1e6, 1e7];
/// The lecture's ε values.
const EPSILONS: [f32; 7] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7];

/// How a moved scene is held and rendered.
#[derive(Clone, Copy, PartialEq)]
enum Input {
    Placed,
    Baked,
    BakedWorld,
}

impl Input {
    const ALL: [Input; 3] = [Input::Placed, Input::Baked, Input::BakedWorld];
    fn name(self) -> &'static str {
        match self {
            Input::Placed => "placed, camera-relative",
            Input::Baked => "baked, camera-relative",
            Input::BakedWorld => "baked, world",
        }
    }
    fn moved(self, scene: &Scene, t: DVec3) -> Scene {
        let mut s = match self {
            Input::Placed => placed(scene.clone(), t),
            Input::Baked | Input::BakedWorld => baked(scene.clone(), t),
        };
        // A placed scene is rebased on its camera as the loaders' anchor on the eye does;
        // a baked one as `auto` does for it.
        s.settings.camera_relative = match self {
            Input::Placed => CameraRelative::On,
            Input::Baked => CameraRelative::Auto,
            Input::BakedWorld => CameraRelative::Off,
        };
        s.camera_relative();
        s
    }
}

struct Row {
    scene: String,
    input: Input,
    axis: &'static str,
    offset: f64,
    method: String,
    seconds: f64,
    flip: f64,
    visible: f64,
    acne: f64,
    leak: f64,
}

/// Runs the sweep over `scenes` (name and scene at the origin).
pub(super) fn run(scenes: &[(String, Scene)], args: &TradeoffArgs) -> anyhow::Result<String> {
    let mut rows = Vec::new();
    for (name, scene) in scenes {
        rows.extend(sweep(name, scene, args)?);
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let csv = args.out.join("far.csv");
    std::fs::write(&csv, csv_text(&rows)).with_context(|| format!("cannot write {}", csv.display()))?;
    let md = summary(&rows);
    let path = args.out.join("far.md");
    std::fs::write(&path, &md).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(md)
}

fn methods() -> Vec<AcneMethod> {
    std::iter::once(AcneMethod::Robust).chain(EPSILONS.map(AcneMethod::Epsilon)).collect()
}

fn sweep(name: &str, origin: &Scene, args: &TradeoffArgs) -> anyhow::Result<Vec<Row>> {
    let mut base = origin.clone();
    let s = &mut base.settings;
    let aspect = f64::from(s.height) / f64::from(s.width);
    s.width = args.width;
    s.height = ((f64::from(args.width) * aspect).round() as u32).max(1);
    (s.spp, s.threads, s.acne) = (args.spp, args.threads, AcneMethod::Robust);
    let backend = Backend::default_for_build();
    s.accel = Some(backend);
    let options = AccelOptions { backend, quality: BuildQuality::Medium, ..AccelOptions::default() };
    eprintln!("snell: tradeoff --far: {name}: {}×{}, {} spp, {backend}", s.width, s.height, s.spp);
    let render = |scene: &Scene, accel: &dyn accel::Accel, acne: AcneMethod| -> anyhow::Result<(Film, f64)> {
        let mut scene = scene.clone();
        scene.settings.acne = acne;
        let r = integrator::render_with(&scene, accel, &RenderOptions::default())?;
        Ok((r.film, r.stats.render_seconds))
    };
    let build = |s: &Scene| accel::build_instanced(&s.shapes, &s.instances, &options);
    let accel0 = build(&base)?;
    let reference = render(&base, accel0.as_ref(), AcneMethod::Robust)?.0;
    let mut rows = Vec::new();
    let mut row = |input, axis, offset, method: AcneMethod, (film, seconds): (Film, f64)| -> anyhow::Result<()> {
        let (flip, visible, acne, leak) = classify(&film, &reference)?;
        let method = if method == AcneMethod::Robust { "robust".into() } else { format!("ε={method}") };
        eprintln!(
            "  {name:<12} {:<24} {axis:<4} {offset:>6.0e} {method:<10} ꟻLIP {flip:.5} visible {:.3}% (acne {:.3}%, leak {:.3}%)",
            Input::name(input),
            100.0 * visible,
            100.0 * acne,
            100.0 * leak
        );
        rows.push(Row { scene: name.into(), input, axis, offset, method, seconds, flip, visible, acne, leak });
        Ok(())
    };
    for m in methods() {
        row(Input::Placed, "-", 0.0, m, render(&base, accel0.as_ref(), m)?)?;
    }
    for offset in OFFSETS {
        for (axis, dir) in [("x", DVec3::X), ("y", DVec3::Y), ("z", DVec3::Z), ("xyz", DVec3::ONE)] {
            for input in Input::ALL {
                let scene = input.moved(&base, dir * offset);
                let accel = build(&scene)?;
                for m in methods() {
                    row(input, axis, offset, m, render(&scene, accel.as_ref(), m)?)?;
                }
            }
        }
    }
    Ok(rows)
}

/// Mean ꟻLIP, and the shares of visibly wrong pixels: all, darker and brighter.
fn classify(film: &Film, reference: &Film) -> anyhow::Result<(f64, f64, f64, f64)> {
    let map = metrics::flip(film, reference)?;
    let n = map.len() as f64;
    let (mut darker, mut brighter) = (0usize, 0usize);
    for (i, &e) in map.iter().enumerate() {
        if e < metrics::VISIBLE_FLIP {
            continue;
        }
        let (x, y) = ((i % film.width() as usize) as u32, (i / film.width() as usize) as u32);
        let (a, b) = (film.pixel(x, y), reference.pixel(x, y));
        if a.x + a.y + a.z < b.x + b.y + b.z { darker += 1 } else { brighter += 1 }
    }
    let flip = map.iter().map(|&e| f64::from(e)).sum::<f64>() / n;
    Ok((flip, (darker + brighter) as f64 / n, darker as f64 / n, brighter as f64 / n))
}

fn csv_text(rows: &[Row]) -> String {
    let mut s = String::from("scene,input,axis,offset,method,render_s,flip_mean,visible,acne,leak\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{:e},{},{:.4},{:.6e},{:.6e},{:.6e},{:.6e}",
            r.scene,
            r.input.name(),
            r.axis,
            r.offset,
            r.method,
            r.seconds,
            r.flip,
            r.visible,
            r.acne,
            r.leak
        );
    }
    s
}

/// Per scene, input and method, the worst axis at each offset: mean ꟻLIP and
/// visible % (acne % / leak %).
fn summary(rows: &[Row]) -> String {
    let mut s = String::from(
        "# Far from the origin\n\nPer scene and input, the worst of the four directions (x, y, z, diagonal) at each \
         distance: mean ꟻLIP, then visibly wrong pixels in % (acne: darker, leak: brighter), against the scene at \
         the origin with the robust offset.\n",
    );
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.dedup();
    for scene in scenes {
        for input in Input::ALL {
            let _ = write!(s, "\n## {scene}: {}\n\n| method | 0 |", input.name());
            for o in OFFSETS {
                let _ = write!(s, " {o:.0e} |");
            }
            s.push_str("\n|---|---|");
            s.push_str(&"---|".repeat(OFFSETS.len()));
            s.push('\n');
            let mut names: Vec<&str> = rows.iter().filter(|r| r.scene == scene).map(|r| r.method.as_str()).collect();
            names.dedup();
            names.truncate(methods().len());
            for method in names {
                let _ = write!(s, "| {method} |");
                let cell = |rs: Vec<&Row>| -> String {
                    let Some(w) = rs.iter().max_by(|a, b| a.flip.total_cmp(&b.flip)) else { return "–".into() };
                    let v = rs.iter().map(|r| r.visible).fold(0.0, f64::max);
                    format!(" {:.4}, {:.2}% ({:.2}/{:.2}) |", w.flip, 100.0 * v, 100.0 * w.acne, 100.0 * w.leak)
                };
                let at0 = rows.iter().filter(|r| r.scene == scene && r.offset == 0.0 && r.method == method).collect();
                s.push_str(&cell(at0));
                for o in OFFSETS {
                    let at = rows
                        .iter()
                        .filter(|r| r.scene == scene && r.input == input && r.offset == o && r.method == method)
                        .collect();
                    s.push_str(&cell(at));
                }
                s.push('\n');
            }
        }
    }
    s
}
