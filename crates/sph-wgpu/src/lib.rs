//! # sph-wgpu
//!
//! The SPH simulation of [`sph_core`] as WGSL compute passes through wgpu: cell hash and
//! histogram, a multi-level prefix scan, a deterministic counting-sort scatter, reorder, cell
//! ranges, density and forces over the 27 neighbour cells (with the mirror walls), leapfrog
//! with the walls, and a diagnostics reduction. A stage is one name: `shaders/<stage>.wgsl`,
//! its Rust in `src/passes/<stage>.rs` (pipelines, bindings, dispatch size) and its CPU twin
//! `sph_core::reference::<stage>`; one registry in `src/passes/mod.rs` lists the stages in step
//! order. The tests hold every stage and whole runs to the twins.
//!
//! Compiled pipelines ([`Pipelines`]) are kept apart from per-scene state ([`Simulation`]).
//! [`Simulation::step`] only records into an encoder; the caller submits.
//!
//! ```no_run
//! use sph_wgpu::{context, sph_core::scene::Scene, Pipelines, Simulation};
//!
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     // WGPU_ADAPTER_NAME / WGPU_BACKEND are honoured; else the best GPU, else lavapipe.
//!     let gpu = context::create_headless()?;
//!     let pipelines = Pipelines::new(&gpu.device);
//!     let scene = Scene::builtin("dam_break")?.with_particles(5000);
//!     let mut sim = Simulation::new(&gpu.device, &pipelines, &scene)?;
//!     for _ in 0..10 {
//!         let mut enc = gpu.device.create_command_encoder(&Default::default());
//!         sim.step(&mut enc, 20);
//!         gpu.queue.submit([enc.finish()]);
//!         let d = sim.diagnostics(&gpu.device, &gpu.queue)?; // 80 bytes read back
//!         println!("t = {:.3} s, v_max = {:.2} m/s", sim.time(), d.v_max);
//!     }
//!     let particles = sim.read_particles(&gpu.device, &gpu.queue)?; // ordered by id
//!     println!("particle 0 is at {:?}", particles.pos[0]);
//!     Ok(())
//! }
//! ```
//!
//! A renderer binds [`Simulation::particle_buffer`] directly (it has `VERTEX | STORAGE`
//! usage; [`GpuParticle`] gives the layout), with no copy through the CPU.

pub mod context;
pub mod error;
pub mod layout;
mod passes;
pub mod pipelines;
pub mod readback;
pub mod scan;
pub mod shaders;
pub mod simulation;
pub mod surface;

pub use context::{create_headless, create_headless_with, ContextOptions, GpuContext};
pub use error::GpuError;
pub use layout::{GpuDiagnostics, GpuParams, GpuParticle};
pub use pipelines::Pipelines;
pub use simulation::{GpuStageTimes, IndexBuffer, ParticleBuffer, Simulation, Stage};
pub use sph_core;
pub use surface::{GpuMesh, GpuSurface, GpuSurfaceError, SurfacePipelines};
/// The wgpu this crate is built on (30.x), for callers that need its types.
pub use wgpu;
