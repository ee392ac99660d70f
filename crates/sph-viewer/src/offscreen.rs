//! One frame rendered into a texture and read back: `sph-viewer --screenshot`, the tests, and
//! any tool that wants a picture of a simulation without a window.

use crate::camera::OrbitCamera;
use crate::renderer::{depth_view, Content, RenderError, Renderer};
use crate::style::Style;
use crate::view::ViewUniforms;
use sph_core::io::{atomic_write, WriteError};
use sph_core::reference::ParticleSnapshot;
use sph_core::surface::SurfaceParams;
use sph_core::SimParams;
use sph_wgpu::{GpuParticle, GpuSurface, Simulation};
use std::path::Path;

/// The offscreen colour format: 8-bit sRGB, as a PNG stores it.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// An RGBA8 picture, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height * 4` bytes, sRGB, alpha 255.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The pixel at column `x`, row `y` (0 at the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Encodes the image as PNG into `w`.
    pub fn write_png<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&self.rgba)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }

    /// Writes the image as a PNG file atomically (a temporary file renamed onto `path`), so
    /// an interrupted run never leaves half a picture.
    pub fn save_png(&self, path: &Path) -> Result<(), WriteError> {
        atomic_write(path, |w| self.write_png(w))
    }
}

/// Renders one frame of `binding` into a `width` × `height` texture and reads it back.
/// `renderer` must have been made for [`FORMAT`].
pub fn render_image<'a>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    renderer: &Renderer,
    content: impl Into<Content<'a>>,
    uniforms: &ViewUniforms,
    width: u32,
    height: u32,
) -> Result<Image, RenderError> {
    assert_eq!(renderer.format(), FORMAT, "offscreen renderer format");
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("sph.viewer.offscreen"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let color = target.create_view(&Default::default());
    let depth = depth_view(device, width, height);
    // Rows of a texture-to-buffer copy are padded to 256 bytes.
    let row = 4 * width;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sph.viewer.offscreen.readback"),
        size: padded as u64 * height as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("sph.viewer.offscreen"),
    });
    renderer.draw(queue, &mut encoder, &color, &depth, content, uniforms);
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &target,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        size,
    );
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let mut rgba = Vec::with_capacity((row * height) as usize);
    {
        let mapped = staging
            .get_mapped_range(..)
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        for r in 0..height as usize {
            let start = r * padded as usize;
            rgba.extend_from_slice(&mapped[start..start + row as usize]);
        }
    }
    staging.unmap();
    Ok(Image {
        width,
        height,
        rgba,
    })
}

/// A picture of `sim` as it is now, from the default camera (or `camera`), in `style` (or
/// the simulation's default style).
pub fn snapshot(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sim: &Simulation,
    width: u32,
    height: u32,
    camera: Option<&OrbitCamera>,
    style: Option<&Style>,
) -> Result<Image, RenderError> {
    let renderer = Renderer::new(device, FORMAT);
    let binding = renderer.bind_simulation(device, sim)?;
    let uniforms = snapshot_view(sim, width, height, camera, style);
    render_image(device, queue, &renderer, &binding, &uniforms, width, height)
}

/// The uniforms of a snapshot: the default camera and style unless given.
fn snapshot_view(
    sim: &Simulation,
    width: u32,
    height: u32,
    camera: Option<&OrbitCamera>,
    style: Option<&Style>,
) -> ViewUniforms {
    let aspect = width as f32 / height as f32;
    let p = sim.params();
    let camera = camera
        .copied()
        .unwrap_or_else(|| OrbitCamera::framing(p.box_min, p.box_max, aspect));
    let style = style.copied().unwrap_or_else(|| Style::for_simulation(sim));
    ViewUniforms::for_simulation(&camera, aspect, sim, &style)
}

/// [`snapshot`] of the fluid's surface instead of its particles: meshed on the GPU by
/// `mesher` from the simulation's buffer, drawn from the mesh's buffers.
#[allow(clippy::too_many_arguments)]
pub fn snapshot_surface(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sim: &Simulation,
    mesher: &mut GpuSurface,
    params: &SurfaceParams,
    width: u32,
    height: u32,
    camera: Option<&OrbitCamera>,
) -> Result<Image, RenderError> {
    let renderer = Renderer::new(device, FORMAT);
    let uniforms = snapshot_view(sim, width, height, camera, None);
    let binding = mesher
        .reconstruct_simulation_on_gpu(device, queue, sim, params)?
        .map(|mesh| renderer.bind_surface(device, &mesh))
        .transpose()?;
    let content = binding.as_ref().map_or(Content::Nothing, Content::Surface);
    render_image(device, queue, &renderer, content, &uniforms, width, height)
}

/// Pictures of a run frame after frame, from the simulation's own buffer or from particles
/// any solver holds on the CPU (uploaded into a buffer kept between frames): what a batch run
/// needs to write one PNG per output frame (`sph run --png`). Same renderer, camera and
/// colours as the window.
pub struct FrameWriter {
    renderer: Renderer,
    upload: Option<(wgpu::Buffer, usize)>,
    camera: OrbitCamera,
    style: Style,
    params: SimParams,
    width: u32,
    height: u32,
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
            upload: None,
            camera: OrbitCamera::framing(params.box_min, params.box_max, aspect),
            style: Style::for_params(params),
            params: *params,
            width,
            height,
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
        render_image(
            device,
            queue,
            &self.renderer,
            content,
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
        self.upload(device, queue, snap);
        let (buffer, _) = self.upload.as_ref().expect("just made");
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
        self.upload(device, queue, snap);
        let (buffer, _) = self.upload.as_ref().expect("just made");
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

    /// Copies `snap` into the upload buffer, grown when it is too small.
    fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, snap: &ParticleSnapshot) {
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
        if self.upload.as_ref().is_none_or(|(_, cap)| *cap < n) {
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.viewer.frames.particles"),
                size: (n * std::mem::size_of::<GpuParticle>()) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.upload = Some((buffer, n));
        }
        let (buffer, _) = self.upload.as_ref().expect("just made");
        queue.write_buffer(buffer, 0, bytemuck::cast_slice(&particles));
    }
}

/// Parses a picture size `WxH` (as `--size` and `--png-size` take it), 1 to 16384 pixels a side.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} is not WxH (e.g. 1280x720)"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (1..=16384).contains(&n))
            .ok_or_else(|| format!("{v:?} is not a size of 1 to 16384 pixels"))
    };
    Ok((parse(w)?, parse(h)?))
}
