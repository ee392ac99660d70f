//! The files of `sph mesh`: particle files read by extension (with the spacing they carry),
//! meshes written by extension, and the checks on names and folders made before any work.

use anyhow::{bail, Result};
use glam::Vec3;
use sph_core::io::{
    read_particles_file, read_vtk_particles_file, read_vtu_particles_file, read_xyz_file,
};
use sph_core::surface::Mesh;
use std::path::Path;

/// A spacing \[m\] and where it was found ("from the file", …).
pub type Noted = (f32, &'static str);

/// Positions of a particle file, by its extension, and the spacing it gives, with where that
/// came from: the file's own data, else (XYZ) the summary.json of the run beside it.
pub fn read_positions(path: &Path) -> Result<(Vec<Vec3>, Option<Noted>)> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let (pos, spacing) = match ext.as_str() {
        "vtk" => {
            let p = read_vtk_particles_file(path)?;
            (p.pos, p.spacing)
        }
        "vtu" => {
            let p = read_vtu_particles_file(path)?;
            (p.pos, p.spacing)
        }
        "xyz" => (read_xyz_file(path)?, None),
        _ => {
            let p = read_particles_file(path)?;
            (p.pos, p.spacing)
        }
    };
    // Our PLY, VTK and VTU frames carry their spacing: one of them without it is another
    // tool's, which the summary.json of a run in the same folder does not describe.
    let noted = match spacing {
        Some(s) => Some((s, "from the file")),
        None if ext == "xyz" => {
            spacing_beside(path, &ext).map(|s| (s, "from the summary.json beside it"))
        }
        None => None,
    };
    Ok((pos, noted))
}

/// The spacing in the summary.json of the `sph run` that wrote frames of format `ext` in the
/// folder of `file` (raw XYZ frames carry nothing else).
fn spacing_beside(file: &Path, ext: &str) -> Option<f32> {
    let text = std::fs::read_to_string(folder_of(file).join("summary.json")).ok()?;
    let summary: serde_json::Value = serde_json::from_str(&text).ok()?;
    if summary["particle_format"] != ext {
        return None;
    }
    let s = summary["spacing"].as_f64()? as f32;
    sph_core::io::spacing::plausible(s).then_some(s)
}

/// Writes `mesh` as OBJ or binary PLY, by the extension of `path`.
pub fn write_mesh(path: &Path, mesh: &Mesh, comments: &[&str]) -> Result<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "obj" => sph_core::io::write_obj_file(path, mesh, comments)?,
        "ply" => sph_core::io::write_mesh_ply_file(path, mesh, comments)?,
        _ => bail!(
            "cannot tell the mesh format of {}: name it .obj or .ply",
            path.display()
        ),
    }
    Ok(())
}

/// True when `a` and `b` are one existing file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The folder a file name lies in (`.` for a bare name).
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Refuses an output whose folder does not exist, before any particle is read.
pub fn check_folder(output: &Path) -> Result<()> {
    let dir = folder_of(output);
    if !dir.is_dir() {
        bail!(
            "cannot write {}: the folder {} does not exist",
            output.display(),
            dir.display()
        );
    }
    Ok(())
}
