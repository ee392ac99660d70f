//! A picture per frame of a batch run (`sph run --png`), drawn from the GPU simulation's own
//! buffer or from particles any solver holds on the CPU.

use crate::camera::OrbitCamera;
use crate::image::Image;
use crate::obstacles::ObstacleMeshes;
use crate::offscreen::{render_image, FORMAT};
use crate::renderer::{Content, ObstacleBinding, RenderError, Renderer};
use crate::style::Style;
use crate::view::ViewUniforms;
use sph_core::reference::ParticleSnapshot;
use sph_core::surface::SurfaceParams;
use sph_core::SimParams;
use sph_wgpu::{GpuParticle, GpuSurface, Simulation};

/// Pictures of a run frame after frame, from the simulation's own buffer or from particles
/// any solver holds on the CPU (uploaded into a buffer kept between frames): what a batch run
/// needs to write one PNG per output frame (`sph run --png`). Same renderer, camera and
/// colours as the window.
pub struct FrameWriter {
    renderer: Renderer,
    upload: Upload,
    camera: OrbitCamera,
    style: Style,
    params: SimParams,
    width: u32,
    height: u32,
    /// The scene's mesh obstacles, drawn with every frame.
    obstacles: Option<(ObstacleMeshes, ObstacleBinding)>,
}

impl std::fmt::Debug for FrameWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameWriter")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl FrameWriter {
    /// Frames of `width` × `height` of a scene with parameters `params`, from the default
    /// camera in the default style.
    pub fn new(device: &wgpu::Device, params: &SimParams, width: u32, height: u32) -> Self {
        let aspect = width as f32 / height as f32;
        Self {
            renderer: Renderer::new(device, FORMAT),
            upload: Upload::default(),
            camera: OrbitCamera::framing(params.box_min, params.box_max, aspect),
            style: Style::for_params(params),
            params: *params,
            width,
            height,
            obstacles: None,
        }
    }

    /// Draws `meshes` (a scene's obstacles, [`ObstacleMeshes::of_geometry`]) with every frame
    /// from now on, at the time [`FrameWriter::set_time`] last gave.
    pub fn set_obstacles(&mut self, device: &wgpu::Device, meshes: Option<ObstacleMeshes>) {
        self.obstacles = meshes.map(|m| {
            let b = self.renderer.bind_obstacles(device, &m);
            (m, b)
        });
    }

    /// Puts the moving obstacles at their pose at time `t` \[s\] for the next frames.
    pub fn set_time(&self, queue: &wgpu::Queue, t: f64) {
        if let Some((m, _)) = &self.obstacles {
            m.set_time(queue, t);
        }
    }

    /// The camera, to move it between frames.
    pub fn camera_mut(&mut self) -> &mut OrbitCamera {
        &mut self.camera
    }

    /// The style, to change colours between frames.
    pub fn style_mut(&mut self) -> &mut Style {
        &mut self.style
    }

    fn uniforms(&self) -> ViewUniforms {
        let aspect = self.width as f32 / self.height as f32;
        ViewUniforms::new(
            &self.camera,
            aspect,
            self.params.box_min,
            self.params.box_max,
            &self.style,
        )
    }

    fn render<'a>(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        content: impl Into<Content<'a>>,
    ) -> Result<Image, RenderError> {
        let u = self.uniforms();
        let obstacles = self.obstacles.as_ref().map(|(_, b)| b);
        render_image(
            device,
            queue,
            &self.renderer,
            content.into().with_obstacles(obstacles),
            &u,
            self.width,
            self.height,
        )
    }

    /// A frame of the GPU simulation, drawn from its state buffer.
    pub fn render_simulation(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        sim: &Simulation,
    ) -> Result<Image, RenderError> {
        let binding = self.renderer.bind_simulation(device, sim)?;
        self.render(device, queue, &binding)
    }

    /// A frame of particles held on the CPU (a `CpuSolver::snapshot`, or `read_particles`).
    pub fn render_snapshot(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snap: &ParticleSnapshot,
    ) -> Result<Image, RenderError> {
        let buffer = self.upload.fill(device, queue, snap);
        let binding = self.renderer.bind(device, buffer, snap.pos.len() as u32)?;
        self.render(device, queue, &binding)
    }

    /// The surface of particles held on the CPU: uploaded once, meshed on the GPU by
    /// `mesher` (made on `device`) at the particles' `spacing`, drawn from the mesh's buffers.
    pub fn render_snapshot_surface(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snap: &ParticleSnapshot,
        mesher: &mut GpuSurface,
        spacing: f32,
        params: &SurfaceParams,
    ) -> Result<Image, RenderError> {
        let buffer = self.upload.fill(device, queue, snap);
        let mesh = mesher.reconstruct_buffer_on_gpu(
            device,
            queue,
            buffer,
            std::mem::size_of::<GpuParticle>() as u64,
            snap.pos.len() as u32,
            spacing,
            params,
        )?;
        let binding = mesh
            .map(|m| self.renderer.bind_surface(device, &m))
            .transpose()?;
        let content = binding.as_ref().map_or(Content::Nothing, Content::Surface);
        self.render(device, queue, content)
    }
}

/// The particles of CPU snapshots on the device: one buffer, kept between frames and grown when
/// a snapshot does not fit.
#[derive(Default)]
struct Upload {
    /// The buffer and how many particles it holds.
    buffer: Option<(wgpu::Buffer, usize)>,
}

impl Upload {
    /// The buffer, holding `snap`'s particles at its start.
    fn fill(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snap: &ParticleSnapshot,
    ) -> &wgpu::Buffer {
        let particles: Vec<GpuParticle> = snap
            .pos
            .iter()
            .zip(&snap.vel)
            .zip(&snap.density)
            .enumerate()
            .map(|(i, ((&p, &v), &rho))| GpuParticle {
                density: rho,
                ..GpuParticle::new(p, v, i as u32)
            })
            .collect();
        let n = particles.len().max(1);
        if self.buffer.as_ref().is_none_or(|(_, cap)| *cap < n) {
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.viewer.frames.particles"),
                size: (n * std::mem::size_of::<GpuParticle>()) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.buffer = Some((buffer, n));
        }
        let (buffer, _) = self.buffer.as_ref().expect("made above");
        queue.write_buffer(buffer, 0, bytemuck::cast_slice(&particles));
        buffer
    }
}
