//! # sph-viewer
//!
//! Draws the GPU simulation's own particle buffer ([`sph_wgpu::Simulation::particle_buffer`])
//! as shaded spheres, with no copy through the CPU: camera-facing quads read the buffer as
//! storage in the vertex shader and are ray-cast per pixel against the exact sphere, which
//! gives each pixel its normal and writes its true depth, so spheres intersect correctly.
//! Or the fluid's surface: meshed on the GPU ([`sph_wgpu::GpuSurface`]) and drawn from the
//! mesh's own buffers ([`sph_wgpu::GpuMesh`]), no copy either.
//!
//! - [`renderer`]: draws a particle buffer or a surface mesh, and the box, into any colour +
//!   depth view.
//! - [`view`]: the uniform block every render shader reads (camera, box, light, colours).
//! - [`style`]: how the particles are coloured (by speed or density) and sized.
//! - [`camera`]: orbit, pan and zoom, with a default framing of the box.
//! - [`offscreen`]: one frame into a texture and read back (`--screenshot`, [`snapshot`] and
//!   [`snapshot_surface`]).
//! - [`frame_bench`]: the frame loop without a window, timed (`--bench-frames`): steps and
//!   drawing, drawing alone, steps alone.
//! - [`frames`]: [`FrameWriter`], a picture per frame of a batch run, from any solver.
//! - [`obstacles`]: a scene's mesh obstacles on the GPU, uploaded once, drawn at their pose
//!   each frame, opaque or see-through.
//! - [`image`]: the picture read back ([`Image`]), saved as PNG.
//! - [`export`]: the `o` key's numbered surface meshes.
//! - `app` (feature `window`, on by default): the live window (winit).
//!
//! ```no_run
//! use sph_viewer::offscreen::snapshot;
//! use sph_wgpu::{context, sph_core::scene::Scene, Pipelines, Simulation};
//!
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     let gpu = context::create_headless()?;
//!     let pipelines = Pipelines::new(&gpu.device)?;
//!     let scene = Scene::builtin("dam_break")?;
//!     let mut sim = Simulation::new(&gpu.device, &pipelines, &scene)?;
//!     let mut enc = gpu.device.create_command_encoder(&Default::default());
//!     sim.step(&mut enc, 500);
//!     gpu.queue.submit([enc.finish()]);
//!     let image = snapshot(&gpu.device, &gpu.queue, &sim, 800, 450, None, None)?;
//!     image.save_png("dam_break.png".as_ref())?;
//!     Ok(())
//! }
//! ```

#[cfg(feature = "window")]
pub mod app;
pub mod camera;
pub mod export;
pub mod frame_bench;
pub mod frames;
pub mod image;
pub mod obstacles;
pub mod offscreen;
pub mod renderer;
pub mod shaders;
pub mod style;
pub mod view;

pub use camera::OrbitCamera;
pub use frames::FrameWriter;
pub use image::{parse_size, Image};
pub use obstacles::{ObstacleMeshes, Opacity};
pub use offscreen::{render_image, snapshot, snapshot_surface};
pub use renderer::{
    Content, Drawn, ObstacleBinding, ParticleBinding, RenderError, Renderer, SurfaceBinding,
};
pub use style::{ColorMode, Style};
pub use view::ViewUniforms;
