//! The files `sph run` writes per frame: particles as PLY, VTK or XYZ (`--format`), and with
//! `--mesh` the surface as `mesh_0000.obj` (or binary `mesh_0000.ply`, `--mesh-format`).

use anyhow::Result;
use clap::ValueEnum;
use sph_core::io::{
    write_particles_file, write_vtk_particles_file, write_xyz_file, ParticleFields,
};
use sph_core::reference::ParticleSnapshot;
use std::path::Path;

/// `--format` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ParticleFormat {
    /// Binary PLY: x y z vx vy vz density pressure id (Blender, ParaView, splashsurf).
    Ply,
    /// Binary legacy VTK POLYDATA with velocity, density, pressure, id (ParaView).
    Vtk,
    /// Raw little-endian f32 x y z, positions only (splashsurf's `.xyz`).
    Xyz,
}

impl ParticleFormat {
    pub fn name(self) -> &'static str {
        match self {
            ParticleFormat::Ply => "ply",
            ParticleFormat::Vtk => "vtk",
            ParticleFormat::Xyz => "xyz",
        }
    }
}

/// `particles_0007.ply` and the like.
pub fn particle_name(k: u32, format: ParticleFormat) -> String {
    format!("particles_{k:04}.{}", format.name())
}

/// `--mesh-format` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MeshFormat {
    /// Wavefront OBJ text: v, vn, f a//a (Blender, ParaView, MeshLab, any mesh tool).
    Obj,
    /// Binary PLY with normals: about a quarter of the OBJ's bytes, and quicker to write.
    Ply,
}

impl MeshFormat {
    pub fn name(self) -> &'static str {
        match self {
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
        }
    }
}

/// `mesh_0007.obj` and the like.
pub fn mesh_name(k: u32, format: MeshFormat) -> String {
    format!("mesh_{k:04}.{}", format.name())
}

/// Writes one frame's particles atomically in `format` (XYZ holds no comments).
pub fn write_particles(
    format: ParticleFormat,
    path: &Path,
    snap: &ParticleSnapshot,
    comments: &[&str],
) -> Result<()> {
    let fields = ParticleFields::from(snap);
    match format {
        ParticleFormat::Ply => write_particles_file(path, &fields, comments)?,
        ParticleFormat::Vtk => write_vtk_particles_file(path, &fields, comments)?,
        ParticleFormat::Xyz => write_xyz_file(path, &snap.pos)?,
    }
    Ok(())
}
