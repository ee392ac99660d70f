//! File formats, every file written atomically.
//!
//! - [`atomic`]: [`atomic_write`], write to a temporary file beside the target, sync, rename;
//!   an error leaves any earlier file intact.
//! - [`ply`]: particle files (binary little-endian PLY: `x y z vx vy vz density pressure id`)
//!   and a PLY reader (ascii and binary little-endian).
//! - [`obj`]: surface meshes as Wavefront OBJ (`v`, `vn`, `f a//a`) and an OBJ reader.
//! - [`ply_mesh`]: surface meshes as binary little-endian PLY (`x y z nx ny nz`, face lists).
//! - [`vtk`]: particle files as binary legacy VTK (POLYDATA points, velocity, density,
//!   pressure, id) for ParaView, and a reader.
//! - [`xyz`]: particle positions as raw little-endian f32 triplets (splashsurf's `.xyz`).

pub mod atomic;
pub mod obj;
pub mod ply;
pub mod ply_mesh;
pub mod vtk;
pub mod xyz;

pub use atomic::{atomic_write, stale_temporaries, WriteError};
pub use obj::{read_obj, read_obj_file, write_obj, write_obj_file, ObjError};
pub use ply::{
    read_particles, read_particles_file, write_particles, write_particles_file, ParticleFields,
    PlyError, PlyParticles,
};
pub use ply_mesh::{write_mesh_ply, write_mesh_ply_file};
pub use vtk::{
    read_vtk_particles, read_vtk_particles_file, write_vtk_particles, write_vtk_particles_file,
    VtkError,
};
pub use xyz::{read_xyz_file, write_xyz, write_xyz_file, XyzError};
