//! `rayshoot spd`: a generated SPD scene as NFF.

use std::path::PathBuf;

use clap::Args;

use rsa::spd::generate;
use rsa::spd::nff;

use crate::{print_whole, Fail};

#[derive(Args)]
pub(crate) struct SpdArgs {
    /// Scene type: balls, gears, jacks, lattice, mount, rings, sombrero, teapot, tetra or tree
    name: String,
    /// Size factor (Table 1: balls 4, gears 4, jacks 4, lattice 12, mount 6, rings 7, sombrero 2, teapot 12, tetra 6, tree 11)
    size: u32,
    /// Output file (default: standard output)
    #[arg(short = 'o', long = "output", value_name = "FILE.nff")]
    output: Option<PathBuf>,
}

pub(crate) fn run(a: SpdArgs) -> Result<(), Fail> {
    let scene = generate::generate(&a.name, a.size).map_err(Fail::usage)?;
    match &a.output {
        Some(p) => nff::write_to(&scene, p).map_err(|e| Fail::failure(e.to_string())),
        None => print_whole(&nff::write(&scene), "the scene"),
    }
}
