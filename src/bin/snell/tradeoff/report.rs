//! Writing a sweep's results: per knob a CSV and an SVG plot, `summary.md`, and the
//! images with `--images`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;

use snell::accel::Backend;
use snell::film::{Film, metrics};

use super::{Job, Knob, Row, TradeoffArgs};

/// Writes `KNOB.csv` and `KNOB.svg` for each knob swept and `summary.md` into `--out`;
/// returns the summary.
pub(super) fn write(jobs: &[Job], rows: &[Row], args: &TradeoffArgs) -> anyhow::Result<String> {
    let knobs: Vec<Knob> = Knob::ALL.into_iter().filter(|k| rows.iter().any(|r| r.knob == *k)).collect();
    for &knob in &knobs {
        let of: Vec<&Row> = rows.iter().filter(|r| r.knob == knob).collect();
        let csv = args.out.join(format!("{}.csv", knob.name()));
        std::fs::write(&csv, csv_text(&of)).with_context(|| format!("cannot write {}", csv.display()))?;
        let svg = args.out.join(format!("{}.svg", knob.name()));
        plot(&svg, knob, &of)?;
    }
    let summary = summary(jobs, rows, &knobs, args);
    let path = args.out.join("summary.md");
    std::fs::write(&path, &summary).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(summary)
}

/// Writes `film` as `--out`/SCENE-KNOB-SETTING.png, the name reduced to `[A-Za-z0-9.-]`.
pub(super) fn write_image(
    args: &TradeoffArgs,
    scene: &str,
    knob: Knob,
    setting: &str,
    film: &Film,
) -> anyhow::Result<()> {
    let scene = Path::new(scene).file_stem().map_or_else(|| scene.into(), |s| s.to_string_lossy());
    let name: String = format!("{scene}-{}-{setting}", knob.name())
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' })
        .collect();
    Ok(film.write(&args.out.join(format!("{name}.png")))?)
}

fn csv_text(rows: &[&Row]) -> String {
    let mut s = String::from(
        "scene,knob,setting,reference,build_s,render_s,time_s,time_vs_reference,rays,rmse,rel_mse,flip_mean,visible_fraction\n",
    );
    for r in rows {
        let e = &r.error;
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6},{:.6},{:.6},{:.4},{},{:.6e},{:.6e},{:.6e},{:.6e}",
            r.scene,
            r.knob.name(),
            r.setting,
            r.reference,
            r.build_s,
            r.render_s,
            r.time_s,
            r.time_ratio,
            r.rays,
            e.rmse,
            e.rel_mse,
            e.flip_mean,
            e.visible_fraction
        );
    }
    s
}

/// Mean ꟻLIP against relative time, one series per scene, each point labelled.
fn plot(path: &Path, knob: Knob, rows: &[&Row]) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: cannot draw the plot: {e}", path.display());
    let x_max = rows.iter().map(|r| r.time_ratio).fold(1.0, f64::max) * 1.15;
    let y_max = rows.iter().map(|r| r.error.flip_mean).fold(1e-3, f64::max) * 1.15;
    let root = SVGBackend::new(path, (800, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(knob.title(), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc(if knob.rebuilds() { "build + render time / reference" } else { "render time / reference" })
        .y_desc("mean FLIP against the reference")
        .draw()
        .map_err(|e| fail(&e))?;
    let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.dedup();
    for (i, scene) in scenes.iter().enumerate() {
        let color = colors[i % colors.len()];
        let points: Vec<(f64, f64, &str)> = rows
            .iter()
            .filter(|r| r.scene == *scene)
            .map(|r| (r.time_ratio, r.error.flip_mean, r.setting.as_str()))
            .collect();
        chart
            .draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), color.stroke_width(1)))
            .map_err(|e| fail(&e))?
            .label(*scene)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        chart.draw_series(points.iter().map(|p| Circle::new((p.0, p.1), 3, color.filled()))).map_err(|e| fail(&e))?;
        chart
            .draw_series(points.iter().map(|p| {
                EmptyElement::at((p.0, p.1)) + Text::new(p.2.to_string(), (5, -12), ("sans-serif", 11).into_font())
            }))
            .map_err(|e| fail(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

fn summary(jobs: &[Job], rows: &[Row], knobs: &[Knob], args: &TradeoffArgs) -> String {
    let mut s = String::from("# Speed against accuracy, per knob\n\n");
    let _ = writeln!(
        s,
        "Made by `snell tradeoff` (snell {}): each knob swept alone against a reference render \
         by the same program (for `showcase-far`, the showcase at the origin): max depth 16, exact Fresnel, robust offset, throughput cutoff 0, \
         64 wavelengths on dispersive scenes (RGB on the others), {} at medium quality with \
         the robust flag, {} spp ({} spp for the spp and spectral sweeps). Width {} pixels, {} thread(s) \
         (0: one per core). Times are render times, build included for the Embree and BVH \
         knobs, medians of {} runs; ×t is the median of the ratios of {} runs, each timed right \
         after a run of the base render (the reference's settings at {} spp, so for the spp \
         sweep too), and is the figure to compare: the machine's load cancels in it.\n",
        snell::VERSION,
        Backend::default_for_build(),
        args.spp,
        args.reference_spp,
        args.width,
        args.threads,
        args.reps,
        args.reps,
        args.spp
    );
    let _ = writeln!(
        s,
        "Metrics: RMSE and relative MSE (ε = {}) of linear radiance; ꟻLIP (LDR, on the sRGB \
         8-bit images, {:.1} pixels per degree), its mean and the share of pixels with ꟻLIP ≥ {} \
         (\"visible\").\n\nBudget: {}.\n",
        metrics::REL_MSE_EPSILON,
        metrics::FLIP_PIXELS_PER_DEGREE,
        metrics::VISIBLE_FLIP,
        args.budget
    );
    let scenes: Vec<&str> = jobs.iter().map(|j| j.name.as_str()).collect();
    for &knob in knobs {
        let _ = writeln!(s, "## {} (`{}`)\n\n![{}]({}.svg)\n", knob.title(), knob.name(), knob.name(), knob.name());
        for scene in &scenes {
            let of: Vec<&Row> = rows.iter().filter(|r| r.knob == knob && r.scene == *scene).collect();
            if of.is_empty() {
                continue;
            }
            let size = jobs.iter().find(|j| j.name == *scene).map(|j| (j.width, j.spp)).unwrap_or_default();
            let _ = writeln!(s, "**{scene}** ({} pixels wide, base {} spp)\n", size.0, size.1);
            s.push_str("| setting | time (s) | ×t | RMSE | relMSE | mean ꟻLIP | visible |\n");
            s.push_str("|---|--:|--:|--:|--:|--:|--:|\n");
            for r in &of {
                let e = &r.error;
                let _ = writeln!(
                    s,
                    "| {}{} | {:.3} | {:.3} | {:.2e} | {:.2e} | {:.5} | {:.3}% |",
                    r.setting,
                    if r.reference { " (reference)" } else { "" },
                    r.time_s,
                    r.time_ratio,
                    e.rmse,
                    e.rel_mse,
                    e.flip_mean,
                    100.0 * e.visible_fraction
                );
            }
            let best =
                of.iter().filter(|r| args.budget.admits(&r.error)).min_by(|a, b| a.time_ratio.total_cmp(&b.time_ratio));
            let _ = match best {
                Some(b) => writeln!(
                    s,
                    "\nCheapest within budget: **{}** ({:.3} s, ×{:.3}, mean ꟻLIP {:.5}, {:.3}% visible).\n",
                    b.setting,
                    b.time_s,
                    b.time_ratio,
                    b.error.flip_mean,
                    100.0 * b.error.visible_fraction
                ),
                None => writeln!(s, "\nNo setting is within budget.\n"),
            };
        }
    }
    s
}
