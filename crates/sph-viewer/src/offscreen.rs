//! One frame rendered into a texture and read back: `sph-viewer --screenshot`, the tests, and
//! any tool that wants a picture of a simulation without a window.

use crate::camera::OrbitCamera;
use crate::image::Image;
use crate::renderer::{depth_view, Content, Drawn, RenderError, Renderer};
use crate::style::Style;
use crate::view::ViewUniforms;
use sph_core::surface::SurfaceParams;
use sph_wgpu::{GpuSurface, Simulation};

/// The offscreen colour format: 8-bit sRGB, as a PNG stores it.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Renders one frame of `content` into a `width` × `height` texture and reads it back.
/// `renderer` must have been made for [`FORMAT`].
pub fn render_image<'a>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    renderer: &Renderer,
    content: impl Into<Drawn<'a>>,
    uniforms: &ViewUniforms,
    width: u32,
    height: u32,
) -> Result<Image, RenderError> {
    assert_eq!(renderer.format(), FORMAT, "offscreen renderer format");
    let target = Target::new(device, width, height);
    let color = target.texture.create_view(&Default::default());
    let depth = depth_view(device, width, height);
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("sph.viewer.offscreen"),
    });
    renderer.draw(queue, &mut encoder, &color, &depth, content, uniforms);
    target.copy_to_staging(&mut encoder);
    queue.submit([encoder.finish()]);
    Ok(Image {
        width,
        height,
        rgba: target.read(device)?,
    })
}

/// The texture a frame is drawn into and the buffer it is read back through.
struct Target {
    texture: wgpu::Texture,
    staging: wgpu::Buffer,
    size: wgpu::Extent3d,
    /// Bytes of a row of pixels.
    row: u32,
    /// Bytes of a row in `staging`: rows of a texture-to-buffer copy are padded to 256 bytes.
    padded: u32,
}

impl Target {
    fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sph.viewer.offscreen"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let row = 4 * width;
        let padded =
            row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph.viewer.offscreen.readback"),
            size: padded as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            texture,
            staging,
            size,
            row,
            padded,
        }
    }

    fn copy_to_staging(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded),
                    rows_per_image: Some(self.size.height),
                },
            },
            self.size,
        );
    }

    /// The picture's rows, without their padding, once the copy has been submitted.
    fn read(&self, device: &wgpu::Device) -> Result<Vec<u8>, RenderError> {
        let readback = |e: &dyn std::fmt::Display| RenderError::Readback(e.to_string());
        let (tx, rx) = std::sync::mpsc::channel();
        self.staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| readback(&e))?;
        rx.recv()
            .map_err(|e| readback(&e))?
            .map_err(|e| readback(&e))?;
        let height = self.size.height as usize;
        let mut rgba = Vec::with_capacity(self.row as usize * height);
        {
            let mapped = self
                .staging
                .get_mapped_range(..)
                .map_err(|e| readback(&e))?;
            for r in 0..height {
                let start = r * self.padded as usize;
                rgba.extend_from_slice(&mapped[start..start + self.row as usize]);
            }
        }
        self.staging.unmap();
        Ok(rgba)
    }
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
