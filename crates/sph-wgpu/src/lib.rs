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
//! ## Substeps
//!
//! `sim.step(&mut encoder, substeps)` records `substeps` whole time steps of the scene's Δt
//! ([`sph_core::Derived::dt`], fixed by the stability limits) into one encoder: substeps do
//! not split Δt, they batch steps, and the simulated time advances by `substeps`·Δt
//! ([`Simulation::time`]). Untimed steps share one compute pass and nothing comes back to the
//! CPU between them, so more substeps per encoder mean fewer submissions and read-backs; a
//! viewer records one frame's worth (`sph run` records at most 256 a submission).
//! Keep one submission to well under a second of GPU work: desktop drivers reset a GPU that
//! runs one command buffer for seconds.
//!
//! ## Limits and features
//!
//! Every entry point keeps to WebGPU's default limits ([`wgpu::Limits::default`]: 8 storage
//! buffers a stage, 256 invocations a workgroup, 128 MiB a binding), and the simulation to
//! the downlevel ones ([`wgpu::Limits::downlevel_defaults`]: 4 storage buffers a stage). The
//! needs are read from the shaders by naga ([`requirements`]); [`required_limits`] gives them
//! for an app that makes its own device ([`solver_limits`] for the simulation alone), and
//! [`Pipelines::new`], [`SurfacePipelines::new`] and [`Simulation::new`] refuse a device below
//! them with [`GpuError::LimitTooLow`], which names the limit, the device's value and the
//! need, before anything is compiled. No feature is required ([`required_features`]);
//! `TIMESTAMP_QUERY` is used for per-stage timings where the device has it. A scene's size
//! is bounded by `max_storage_buffer_binding_size` (48 bytes a particle in the state buffer;
//! the sorted copy's two arrays, which the neighbour loops read, take 16 each) and
//! `max_buffer_size`; `Simulation::new` refuses one past them with [`GpuError::TooLarge`].
//!
//! ## glam
//!
//! Positions and vectors are [`glam`] 0.34 types (`Vec3`), re-exported as `sph_wgpu::glam`
//! (and `sph_core::glam`), so code that builds scenes needs no `glam` dependency of its own.
//!
//! ## Example
//!
//! A device made by the app with exactly the limits the crate needs (runs on lavapipe too):
//!
//! ```
//! use sph_wgpu::{glam::Vec3, sph_core::scene::Scene, wgpu, Pipelines, Simulation};
//!
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
//!     let adapter = pollster::block_on(instance.request_adapter(&Default::default()))?;
//!     let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
//!         required_features: sph_wgpu::required_features(),
//!         required_limits: sph_wgpu::required_limits(),
//!         ..Default::default()
//!     }))?;
//!     // What the pipelines need: the mesher binds 8 storage buffers in a stage, the
//!     // simulation 4; no stage has more than 256 invocations a workgroup.
//!     let (all, solver) = (sph_wgpu::required_limits(), sph_wgpu::solver_limits());
//!     assert_eq!(all.max_storage_buffers_per_shader_stage, 8);
//!     assert_eq!(solver.max_storage_buffers_per_shader_stage, 4);
//!     assert_eq!(all.max_compute_invocations_per_workgroup, 256);
//!
//!     let pipelines = Pipelines::new(&device)?; // once per device
//!     let scene = Scene::builtin("dam_break")?.with_particles(1000);
//!     let mut sim = Simulation::new(&device, &pipelines, &scene)?;
//!     for _ in 0..3 {
//!         let mut enc = device.create_command_encoder(&Default::default());
//!         sim.step(&mut enc, 5); // five steps of Δt, one submission
//!         queue.submit([enc.finish()]);
//!         let d = sim.diagnostics(&device, &queue)?; // 80 bytes read back
//!         println!("t = {:.4} s, v_max = {:.3} m/s", sim.time(), d.v_max);
//!     }
//!     let positions: Vec<Vec3> = sim.read_positions(&device, &queue)?; // 12 bytes a particle, by id
//!     let particles = sim.read_particles(&device, &queue)?; // everything, by id
//!     assert_eq!(positions, particles.pos);
//!     Ok(())
//! }
//! ```
//!
//! [`context::create_headless`] makes a device with the adapter's own limits instead (the
//! adapter named by `WGPU_ADAPTER_NAME`, else the best GPU, else lavapipe).
//!
//! Each blocking read-back has an async twin (`read_particles_async`, `read_positions_async`,
//! `diagnostics_async`) for apps with an executor: the copy is submitted at the call, and the
//! future resolves when wgpu's map callback has run, which on native backends happens inside
//! `device.poll` (poll from the app's loop; a browser polls by itself).
//!
//! A renderer binds [`Simulation::particle_buffer`] directly (it has `VERTEX | STORAGE`
//! usage; [`GpuParticle`] gives the layout), with no copy through the CPU.

#![warn(missing_docs)]

pub mod context;
pub mod dfsph;
pub mod error;
pub mod layout;
mod passes;
pub mod pipelines;
pub mod readback;
pub mod requirements;
pub mod scan;
pub mod shaders;
pub mod simulation;
pub mod surface;

pub use context::{create_headless, create_headless_with, ContextOptions, GpuContext};
pub use dfsph::{DfsphPipelines, DfsphSimulation};
pub use error::GpuError;
pub use glam;
pub use layout::{GpuBoundaryParticle, GpuDiagnostics, GpuParams, GpuParticle};
pub use pipelines::Pipelines;
pub use requirements::{dfsph_limits, required_features, required_limits, solver_limits};
pub use simulation::{
    BoundaryStage, GpuStageTimes, IndexBuffer, ParticleBuffer, Simulation, Stage,
};
pub use sph_core;
pub use surface::{GpuMesh, GpuSurface, GpuSurfaceError, SurfacePipelines};
/// The wgpu this crate is built on (30.x), for callers that need its types.
pub use wgpu;
