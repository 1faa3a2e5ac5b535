//! `snell merge`: the parts of a render farm's image ([`snell::film::parts`]) into the
//! image, after checking that they are all there and of one render.

use std::path::PathBuf;

use snell::film::{self, ImageFormat};

#[derive(clap::Args)]
pub struct MergeArgs {
    /// The part files (`snell render --part K/N -o part-K.exr`), in any order.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// The image: .exr (linear float, the same file one render writes) or .png.
    #[arg(short, long)]
    output: PathBuf,
}

pub fn run(args: &MergeArgs) -> anyhow::Result<()> {
    ImageFormat::from_path(&args.output)?;
    film::output::check_writable(&args.output)?;
    let parts = args
        .parts
        .iter()
        .map(|path| film::parts::read_part(path).map(|(film, info)| (path.clone(), film, info)))
        .collect::<snell::Result<Vec<_>>>()?;
    let image = film::parts::merge(&parts)?;
    image.write(&args.output)?;
    crate::print_stdout(&format!("merged {} parts into {}\n", parts.len(), args.output.display()))
}
