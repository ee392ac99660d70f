//! The files `sph run` writes per frame: particles as PLY, VTK, VTU or XYZ (`--format`; VTU
//! frames are listed with their times in `particles.pvd`, [`PVD_NAME`]), and with `--mesh` the
//! surface as `mesh_0000.obj` (or binary `mesh_0000.ply`, `--mesh-format`); what they say
//! about the frame ([`FrameNotes`]).

use anyhow::Result;
use clap::ValueEnum;
use sph_core::io::{
    write_particles_file, write_pvd_file, write_vtk_particles_file, write_vtu_particles_file,
    write_xyz_file, ParticleFields,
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
    /// VTK XML unstructured grid of vertex cells, raw appended binary data, every field, and
    /// particles.pvd listing the frames with their times (ParaView, pyvista, meshio).
    Vtu,
    /// Raw little-endian f32 x y z, positions only (splashsurf's `.xyz`).
    Xyz,
}

impl ParticleFormat {
    pub fn name(self) -> &'static str {
        match self {
            ParticleFormat::Ply => "ply",
            ParticleFormat::Vtk => "vtk",
            ParticleFormat::Vtu => "vtu",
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
    /// Simulated time between frames \[s\]: frame k is at k times this (the VTU collection
    /// lists them so).
    pub frame_interval: f64,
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
        ParticleFormat::Vtu => {
            write_vtu_particles_file(path, &fields, &comments)?;
            if collection_due(notes.frame) {
                let dir = path.parent().unwrap_or(Path::new("."));
                write_collection(dir, notes.frame + 1, notes.frame_interval)?;
            }
        }
        ParticleFormat::Xyz => write_xyz_file(path, &snap.pos)?,
    }
    Ok(())
}

/// The ParaView collection of a VTU run's frames: `particles.pvd`.
pub const PVD_NAME: &str = "particles.pvd";

/// Frames up to which the collection is rewritten after every frame; past them after every
/// (k / this)-th, so that its rewrites cost O(k) bytes per frame at most (a run of a million
/// frames would otherwise write 10^13 bytes of collection). The end of a run rewrites it
/// whatever the frame ([`write_collection`] from `sph run`).
const COLLECTION_EVERY_FRAME: u32 = 10_000;

/// Whether frame `k`'s file is followed by a rewrite of the collection.
fn collection_due(k: u32) -> bool {
    k < COLLECTION_EVERY_FRAME || k.is_multiple_of(k / COLLECTION_EVERY_FRAME)
}

/// Writes `dir/particles.pvd` atomically: frames 0 .. `frames` − 1 of the VTU particle files,
/// frame k at k · `frame_interval` seconds.
pub fn write_collection(dir: &Path, frames: u32, frame_interval: f64) -> Result<()> {
    let list: Vec<(f64, String)> = (0..frames)
        .map(|k| {
            (
                k as f64 * frame_interval,
                particle_name(k, ParticleFormat::Vtu),
            )
        })
        .collect();
    write_pvd_file(&dir.join(PVD_NAME), &list)?;
    Ok(())
}

/// Writes one frame's surface mesh atomically, OBJ or PLY by the extension of `path`.
pub fn write_frame_mesh(path: &Path, mesh: &Mesh, notes: &FrameNotes) -> Result<()> {
    let mut comments = notes.comments();
    comments.push(format!("spacing {} m", notes.spacing));
    let comments: Vec<&str> = comments.iter().map(String::as_str).collect();
    crate::mesh::write_mesh(path, mesh, &comments)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_collection_is_rewritten_every_frame_then_ever_more_rarely() {
        assert!((0..COLLECTION_EVERY_FRAME).all(collection_due));
        // Past 10 000 frames every (k / 10 000)-th: every other frame up to 30 000, …
        assert!(collection_due(20_000) && !collection_due(20_001) && collection_due(20_002));
        let due = (900_000..1_000_000).filter(|&k| collection_due(k)).count();
        assert!((1000..1200).contains(&due), "{due} rewrites");
    }
}
