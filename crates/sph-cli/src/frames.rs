//! The files `sph run` writes per frame: particles as PLY, VTK or XYZ (`--format`), and with
//! `--mesh` the surface as `mesh_0000.obj` (or binary `mesh_0000.ply`, `--mesh-format`); what
//! they say about the frame ([`FrameNotes`]).

use anyhow::Result;
use clap::ValueEnum;
use sph_core::io::{
    write_particles_file, write_vtk_particles_file, write_xyz_file, ParticleFields,
};
use sph_core::reference::ParticleSnapshot;
use sph_core::surface::Mesh;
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

/// What a frame's files say about it besides the particles.
pub struct FrameNotes {
    pub scene: String,
    pub frame: u32,
    /// \[s\]
    pub time: f64,
    pub backend: &'static str,
    pub formulation: &'static str,
    /// The particles' lattice spacing \[m\]: data in the particle files (XYZ holds none; the
    /// summary.json beside them does), a comment in the mesh files.
    pub spacing: f32,
}

impl FrameNotes {
    /// The header comments (PLY comment lines, the VTK title, OBJ `#` lines).
    fn comments(&self) -> Vec<String> {
        vec![
            format!("scene {}", self.scene),
            format!("frame {}", self.frame),
            format!("time {} s", self.time),
            format!("backend {}", self.backend),
            format!("formulation {}", self.formulation),
        ]
    }
}

/// Writes one frame's particles atomically in `format` (XYZ holds positions only).
pub fn write_particles(
    format: ParticleFormat,
    path: &Path,
    snap: &ParticleSnapshot,
    notes: &FrameNotes,
) -> Result<()> {
    let fields = ParticleFields::from(snap).with_spacing(notes.spacing);
    let comments = notes.comments();
    let comments: Vec<&str> = comments.iter().map(String::as_str).collect();
    match format {
        ParticleFormat::Ply => write_particles_file(path, &fields, &comments)?,
        ParticleFormat::Vtk => write_vtk_particles_file(path, &fields, &comments)?,
        ParticleFormat::Xyz => write_xyz_file(path, &snap.pos)?,
    }
    Ok(())
}

/// Writes one frame's surface mesh atomically, OBJ or PLY by the extension of `path`.
pub fn write_frame_mesh(path: &Path, mesh: &Mesh, notes: &FrameNotes) -> Result<()> {
    let mut comments = notes.comments();
    comments.push(format!("spacing {} m", notes.spacing));
    let comments: Vec<&str> = comments.iter().map(String::as_str).collect();
    crate::mesh::write_mesh(path, mesh, &comments)
}
