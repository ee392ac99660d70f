//! The viewer's frame loop without a window, timed: each frame steps the simulation and draws
//! it (the particles, or the surface meshed on the GPU) into an offscreen target, as the
//! window does, with at most two frames in flight (a swap chain's usual depth). For
//! `sph-viewer --bench-frames N`, which says how many frames a second a card sustains.
//!
//! Three loops are timed over the same frames, so that the frame's cost splits into its parts:
//! stepping and drawing (the live viewer), drawing alone (the viewer paused), and stepping
//! alone. Times are wall clock from the first submission to the last frame's completion.

use crate::camera::OrbitCamera;
use crate::offscreen::FORMAT;
use crate::renderer::{depth_view, Content, RenderError, Renderer};
use crate::style::Style;
use crate::view::ViewUniforms;
use sph_core::surface::SurfaceParams;
use sph_wgpu::{GpuSurface, Simulation};
use std::time::Instant;

/// What each frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameView {
    /// The particles as spheres, drawn from the simulation's buffer.
    Particles,
    /// The surface, meshed on the GPU every frame and drawn from the mesh's buffers.
    Surface,
}

/// The timings of one loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopTime {
    /// Frames run.
    pub frames: u64,
    /// Wall time of them all \[s\].
    pub seconds: f64,
}

impl LoopTime {
    /// Frames a second.
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.seconds
    }

    /// Milliseconds a frame.
    pub fn ms(&self) -> f64 {
        1e3 * self.seconds / self.frames as f64
    }
}

/// The three loops of [`frame_loop`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTimes {
    /// Steps then drawing, every frame: the live viewer.
    pub live: LoopTime,
    /// Drawing alone: the paused viewer.
    pub draw: LoopTime,
    /// Steps alone.
    pub step: LoopTime,
    /// Steps a frame.
    pub substeps: u32,
    /// Triangles of the last surface drawn (0 for the particle view).
    pub triangles: u32,
    /// Whether the particles' depth test ran before their fragment stage.
    pub early_depth: bool,
}

/// The offscreen target and what draws into it.
struct Frame<'a> {
    device: &'a wgpu::Device,
    queue: &'a wgpu::Queue,
    renderer: Renderer,
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    uniforms: ViewUniforms,
    /// The submission before the last one: a new frame waits for it (two in flight).
    previous: Option<wgpu::SubmissionIndex>,
    last: Option<wgpu::SubmissionIndex>,
    triangles: u32,
}

impl Frame<'_> {
    fn submit(&mut self, enc: wgpu::CommandEncoder) -> Result<(), RenderError> {
        let index = self.queue.submit([enc.finish()]);
        if let Some(p) = self.previous.take() {
            self.wait(Some(p))?;
        }
        self.previous = self.last.replace(index);
        Ok(())
    }

    fn wait(&self, index: Option<wgpu::SubmissionIndex>) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: index,
                timeout: None,
            })
            .map(drop)
            .map_err(|e| RenderError::Readback(format!("waiting for a frame: {e}")))
    }

    fn finish(&mut self) -> Result<(), RenderError> {
        self.previous = None;
        self.last = None;
        self.wait(None)
    }

    /// One frame: `substeps` steps (none for 0), then the picture unless `draw` is false.
    fn run(
        &mut self,
        sim: &mut Simulation,
        mesher: Option<&mut GpuSurface>,
        substeps: u32,
        draw: bool,
    ) -> Result<(), RenderError> {
        let mut enc = self.device.create_command_encoder(&Default::default());
        if substeps > 0 {
            sim.step(&mut enc, substeps);
        }
        if !draw {
            return self.submit(enc);
        }
        match mesher {
            None => {
                let binding = self.renderer.bind_simulation(self.device, sim)?;
                self.renderer.draw(
                    self.queue,
                    &mut enc,
                    &self.color,
                    &self.depth,
                    &binding,
                    &self.uniforms,
                );
                self.submit(enc)
            }
            Some(mesher) => {
                // The mesher reads the particle buffer in its own submissions: the steps go first.
                self.submit(enc)?;
                let mesh = mesher.reconstruct_simulation_on_gpu(
                    self.device,
                    self.queue,
                    sim,
                    &SurfaceParams::default(),
                )?;
                let binding = mesh
                    .map(|m| self.renderer.bind_surface(self.device, &m))
                    .transpose()?;
                self.triangles = binding.as_ref().map_or(0, |b| b.triangles());
                let content = binding.as_ref().map_or(Content::Nothing, Content::Surface);
                let mut enc = self.device.create_command_encoder(&Default::default());
                self.renderer.draw(
                    self.queue,
                    &mut enc,
                    &self.color,
                    &self.depth,
                    content,
                    &self.uniforms,
                );
                self.submit(enc)
            }
        }
    }
}

/// Runs `frames` frames of `view` at `width` × `height` three ways (see [`FrameTimes`]), each
/// after `warmup` untimed frames; `substeps` steps a frame. `mesher` is needed for
/// [`FrameView::Surface`] (made on `device`).
#[allow(clippy::too_many_arguments)]
pub fn frame_loop(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sim: &mut Simulation,
    mut mesher: Option<&mut GpuSurface>,
    view: FrameView,
    frames: u64,
    warmup: u64,
    substeps: u32,
    (width, height): (u32, u32),
) -> Result<FrameTimes, RenderError> {
    assert!(
        view == FrameView::Particles || mesher.is_some(),
        "the surface view needs a mesher"
    );
    let renderer = Renderer::new(device, FORMAT);
    let color = device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("sph.viewer.frame_bench"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default());
    let aspect = width as f32 / height as f32;
    let p = sim.params();
    let camera = OrbitCamera::framing(p.box_min, p.box_max, aspect);
    let style = Style::for_simulation(sim);
    let early_depth = renderer.early_depth();
    let mut frame = Frame {
        device,
        queue,
        renderer,
        color,
        depth: depth_view(device, width, height),
        uniforms: ViewUniforms::for_simulation(&camera, aspect, sim, &style),
        previous: None,
        last: None,
        triangles: 0,
    };
    let mut timed = |steps: u32, draw: bool| -> Result<LoopTime, RenderError> {
        for _ in 0..warmup {
            let m = mesher.as_deref_mut().filter(|_| view == FrameView::Surface);
            frame.run(sim, m, steps, draw)?;
        }
        frame.finish()?;
        let t = Instant::now();
        for _ in 0..frames {
            let m = mesher.as_deref_mut().filter(|_| view == FrameView::Surface);
            frame.run(sim, m, steps, draw)?;
        }
        frame.finish()?;
        Ok(LoopTime {
            frames,
            seconds: t.elapsed().as_secs_f64(),
        })
    };
    let live = timed(substeps, true)?;
    let draw = timed(0, true)?;
    let step = timed(substeps, false)?;
    Ok(FrameTimes {
        live,
        draw,
        step,
        substeps,
        triangles: frame.triangles,
        early_depth,
    })
}
