//! `snell compare`: how far one image is from another of the same size
//! ([`snell::film::metrics`]): RMSE and relative MSE of linear radiance, mean ꟻLIP and
//! the fraction of pixels whose ꟻLIP is visible.

use std::path::PathBuf;

use snell::film::{input, metrics};

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The image to judge (.exr, or .png decoded from sRGB).
    test: PathBuf,
    /// The reference it is judged against.
    reference: PathBuf,
}

pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let test = input::read(&args.test)?;
    let reference = input::read(&args.reference)?;
    let e = metrics::compare(&test, &reference)?;
    crate::print_stdout(&format!(
        "mean ꟻLIP {:.4}, visible-error pixels {:.3}% (ꟻLIP ≥ {}), RMSE {:.4e}, relMSE {:.4e}\n",
        e.flip_mean,
        100.0 * e.visible_fraction,
        metrics::VISIBLE_FLIP,
        e.rmse,
        e.rel_mse
    ))
}
