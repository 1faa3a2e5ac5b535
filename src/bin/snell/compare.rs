//! `snell compare`: how far one image is from another of the same size
//! ([`snell::film::metrics`]): RMSE and relative MSE of linear radiance, mean ꟻLIP and
//! the fraction of pixels whose ꟻLIP is visible; and the mean colour of each, whose
//! ratio shows a bias that noise does not.

use std::path::PathBuf;

use snell::film::{Film, input, metrics};

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The image to judge (.exr, or .png decoded from sRGB).
    test: PathBuf,
    /// The reference it is judged against.
    reference: PathBuf,
    /// Compare only the pixels [X0, X1) × [Y0, Y1) of both.
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = parse_crop)]
    crop: Option<[u32; 4]>,
}

fn parse_crop(s: &str) -> Result<[u32; 4], String> {
    let v: Vec<u32> =
        s.split(',').map(|p| p.trim().parse::<u32>()).collect::<Result<_, _>>().map_err(|e| format!("'{s}': {e}"))?;
    match v[..] {
        [x0, y0, x1, y1] if x0 < x1 && y0 < y1 => Ok([x0, y0, x1, y1]),
        _ => Err(format!("'{s}': expected X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1")),
    }
}

/// The pixels [x0, x1) × [y0, y1) of `film`.
fn cropped(film: &Film, [x0, y0, x1, y1]: [u32; 4], path: &std::path::Path) -> anyhow::Result<Film> {
    if x1 > film.width() || y1 > film.height() {
        anyhow::bail!(
            "{}: --crop {x0},{y0},{x1},{y1} is outside its {}×{} pixels",
            path.display(),
            film.width(),
            film.height()
        );
    }
    let mut out = Film::new(x1 - x0, y1 - y0);
    for y in y0..y1 {
        for x in x0..x1 {
            out.set_pixel(x - x0, y - y0, film.pixel(x, y));
        }
    }
    Ok(out)
}

pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let mut test = input::read(&args.test)?;
    let mut reference = input::read(&args.reference)?;
    if let Some(crop) = args.crop {
        test = cropped(&test, crop, &args.test)?;
        reference = cropped(&reference, crop, &args.reference)?;
    }
    let e = metrics::compare(&test, &reference)?;
    let mean = |f: &Film| {
        let sum = f
            .pixels()
            .iter()
            .fold([0f64; 3], |s, p| [s[0] + f64::from(p.x), s[1] + f64::from(p.y), s[2] + f64::from(p.z)]);
        sum.map(|c| c / f.pixels().len().max(1) as f64)
    };
    let (a, b) = (mean(&test), mean(&reference));
    crate::print_stdout(&format!(
        "mean ꟻLIP {:.4}, visible-error pixels {:.3}% (ꟻLIP ≥ {}), RMSE {:.4e}, relMSE {:.4e}\n\
         mean colour {:.5} {:.5} {:.5} against {:.5} {:.5} {:.5} (ratio {:.4} {:.4} {:.4})\n",
        e.flip_mean,
        100.0 * e.visible_fraction,
        metrics::VISIBLE_FLIP,
        e.rmse,
        e.rel_mse,
        a[0],
        a[1],
        a[2],
        b[0],
        b[1],
        b[2],
        a[0] / b[0],
        a[1] / b[1],
        a[2] / b[2]
    ))
}
