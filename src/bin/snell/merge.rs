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
    // One part in memory at a time, with the image.
    let mut merge = film::parts::Merge::default();
    for path in &args.parts {
        let (film, info) = film::parts::read_part(path)?;
        merge.add(path, &film, &info)?;
    }
    merge.finish()?.write(&args.output)?;
    crate::print_stdout(&format!("merged {} parts into {}\n", args.parts.len(), args.output.display()))
}
