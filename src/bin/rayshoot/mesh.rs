//! `rayshoot mesh`: a generated benchmark mesh written as PLY or OBJ.

use std::path::PathBuf;

use clap::Args;

use rsa::mesh::{file, generate};

use crate::{check_writable, Fail};

#[derive(Args)]
pub(crate) struct MeshArgs {
    /// Kind: sphere, soup, heightfield, hair, stadium or copies
    kind: String,
    /// About how many triangles
    #[arg(long, value_name = "N", default_value_t = generate::DEFAULT_TRIANGLES as u64,
          value_parser = clap::value_parser!(u64).range(1..=generate::MAX_TRIANGLES as u64))]
    triangles: u64,
    /// The seed: the same kind, count and seed give the same mesh
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Output file, binary PLY or OBJ by its name
    #[arg(long, value_name = "FILE.ply|FILE.obj")]
    out: PathBuf,
}

pub(crate) fn run(a: MeshArgs) -> Result<(), Fail> {
    if !file::is_mesh_name(&a.out) {
        return Err(Fail::usage(format!(
            "--out {}: expected a name ending in .ply or .obj",
            a.out.display()
        )));
    }
    check_writable(&a.out)?;
    let mesh = generate::generate(&a.kind, a.triangles as usize, a.seed)
        .map_err(|e| Fail::usage(e.message))?;
    file::write(&mesh, &a.out)?;
    println!(
        "{}: {} {} triangles ({} of zero area), {} vertices, seed {}",
        a.out.display(),
        a.kind,
        mesh.triangles.len(),
        mesh.zero_area_count(),
        mesh.vertices.len(),
        a.seed
    );
    Ok(())
}
