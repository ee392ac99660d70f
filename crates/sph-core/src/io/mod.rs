//! File formats, every file written atomically.
//!
//! - [`atomic`]: [`atomic_write`], write to a temporary file beside the target, sync, rename;
//!   an error leaves any earlier file intact.
//! - [`ply`]: particle files (binary little-endian PLY: `x y z vx vy vz density pressure id`)
//!   and a PLY reader (ascii and binary little-endian).

pub mod atomic;
pub mod ply;

pub use atomic::{atomic_write, WriteError};
pub use ply::{
    read_particles, read_particles_file, write_particles, write_particles_file, ParticleFields,
    PlyError, PlyParticles,
};
