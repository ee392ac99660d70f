//! Draws a particle buffer ([`sph_wgpu::GpuParticle`]s, e.g. [`sph_wgpu::Simulation::particle_buffer`])
//! into any colour + depth view: ray-cast sphere impostors (`shaders/render_particles.wgsl`,
//! which reads the buffer as storage in the vertex stage, so the frame costs no copy) and the
//! box's wireframe (`shaders/render_box.wgsl`). Or, instead of the particles, the surface
//! mesh that the GPU surface passes left in their buffers ([`sph_wgpu::GpuMesh`],
//! `shaders/render_surface.wgsl`, which pulls its vertices from them: no copy either).

use crate::camera::OrbitCamera;
use crate::shaders;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use sph_core::SimParams;
use sph_wgpu::{GpuMesh, GpuParticle, Simulation};

/// The depth format the renderer draws with.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The colour behind the scene (linear RGB).
pub const BACKGROUND: wgpu::Color = wgpu::Color {
    r: 0.012,
    g: 0.014,
    b: 0.020,
    a: 1.0,
};

/// What the particles' colour shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColorMode {
    /// |v| from 0 (blue) to [`Style::speed_max`] (red).
    #[default]
    Speed,
    /// ρ − ρ0 from −[`Style::density_range`] (blue) to +[`Style::density_range`] (red).
    Density,
}

impl ColorMode {
    /// The other mode.
    pub fn toggled(self) -> Self {
        match self {
            ColorMode::Speed => ColorMode::Density,
            ColorMode::Density => ColorMode::Speed,
        }
    }

    /// Lower-case name, for the title and the console.
    pub fn name(self) -> &'static str {
        match self {
            ColorMode::Speed => "speed",
            ColorMode::Density => "density",
        }
    }
}

/// How the particles are coloured and sized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    pub color_mode: ColorMode,
    /// Speed at the red end of the ramp \[m/s\].
    pub speed_max: f32,
    /// Density deviation at either end of the ramp \[kg/m³\].
    pub density_range: f32,
    /// Sphere radius \[m\].
    pub radius: f32,
    /// Rest density ρ0 \[kg/m³\], the middle of the density ramp.
    pub rest_density: f32,
}

impl Style {
    /// Spheres of half the particle spacing (neighbours at rest touch); the speed ramp tops
    /// out at the free-fall speed over the box's height, √(2 g H), so a dam break's surge
    /// reaches the red end; densities ±3% of ρ0 (a weakly compressible fluid's range).
    pub fn for_params(p: &SimParams) -> Self {
        let height = (p.box_max - p.box_min)
            .dot(p.gravity.normalize_or(Vec3::NEG_Y))
            .abs();
        let g = p.gravity.length();
        let speed_max = (2.0 * g * height).sqrt();
        Self {
            color_mode: ColorMode::Speed,
            speed_max: if speed_max.is_finite() && speed_max > 0.0 {
                speed_max
            } else {
                1.0
            },
            density_range: 0.03 * p.rest_density,
            radius: 0.5 * p.spacing,
            rest_density: p.rest_density,
        }
    }

    /// [`Style::for_params`] of a simulation's parameters.
    pub fn for_simulation(sim: &Simulation) -> Self {
        Self::for_params(sim.params())
    }
}

/// The renderer's uniform block (WGSL `View` in `shaders/shared/view.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ViewUniforms {
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub box_min: [f32; 3],
    pub radius: f32,
    pub box_max: [f32; 3],
    /// 0 speed, 1 density.
    pub color_mode: u32,
    pub light_dir: [f32; 3],
    pub speed_max: f32,
    pub rest_density: f32,
    pub density_range: f32,
    pub _pad: [u32; 2],
}

impl ViewUniforms {
    /// The block for `camera` at aspect ratio `aspect`, the box `box_min`..`box_max` and `style`.
    pub fn new(
        camera: &OrbitCamera,
        aspect: f32,
        box_min: Vec3,
        box_max: Vec3,
        style: &Style,
    ) -> Self {
        // From above, left and behind the eye: the free surface is lit, the walls facing the
        // viewer are in half light.
        let light = Vec3::new(-0.4, 0.8, 0.45).normalize();
        Self {
            view: camera.view().to_cols_array_2d(),
            proj: camera.proj(aspect).to_cols_array_2d(),
            box_min: box_min.to_array(),
            radius: style.radius,
            box_max: box_max.to_array(),
            color_mode: match style.color_mode {
                ColorMode::Speed => 0,
                ColorMode::Density => 1,
            },
            light_dir: light.to_array(),
            speed_max: style.speed_max,
            rest_density: style.rest_density,
            density_range: style.density_range.max(f32::MIN_POSITIVE),
            _pad: [0; 2],
        }
    }

    /// The block for a simulation's box.
    pub fn for_simulation(
        camera: &OrbitCamera,
        aspect: f32,
        sim: &Simulation,
        style: &Style,
    ) -> Self {
        let p = sim.params();
        Self::new(camera, aspect, p.box_min, p.box_max, style)
    }
}

/// A particle buffer bound for drawing, with the number of particles in it.
#[derive(Debug)]
pub struct ParticleBinding {
    bind_group: wgpu::BindGroup,
    count: u32,
}

impl ParticleBinding {
    /// Particles drawn.
    pub fn count(&self) -> u32 {
        self.count
    }
}

/// A surface mesh in GPU buffers bound for drawing.
#[derive(Debug)]
pub struct SurfaceBinding {
    bind_group: wgpu::BindGroup,
    triangles: u32,
}

impl SurfaceBinding {
    /// Triangles drawn.
    pub fn triangles(&self) -> u32 {
        self.triangles
    }
}

/// What a frame shows inside the box.
#[derive(Clone, Copy, Debug)]
pub enum Content<'a> {
    Particles(&'a ParticleBinding),
    Surface(&'a SurfaceBinding),
    /// The box alone (a surface with no triangle).
    Nothing,
}

impl<'a> From<&'a ParticleBinding> for Content<'a> {
    fn from(b: &'a ParticleBinding) -> Self {
        Content::Particles(b)
    }
}

impl<'a> From<&'a SurfaceBinding> for Content<'a> {
    fn from(b: &'a SurfaceBinding) -> Self {
        Content::Surface(b)
    }
}

/// The compiled render pipelines and the uniform buffer; one per target format.
#[derive(Debug)]
pub struct Renderer {
    particles: wgpu::RenderPipeline,
    surface: wgpu::RenderPipeline,
    wireframe: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    surface_layout: wgpu::BindGroupLayout,
    /// The box's bind group: the uniforms alone.
    box_bind: wgpu::BindGroup,
    uniforms: wgpu::Buffer,
    format: wgpu::TextureFormat,
}

/// What the renderer needs that not every adapter has.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The particle shader reads the particle buffer in the vertex stage.
    #[error("adapter {adapter} cannot read three storage buffers in vertex shaders (downlevel flag VERTEX_STORAGE, max_storage_buffers_per_shader_stage), which the particle and surface renderers need")]
    NoVertexStorage { adapter: String },
    /// The particle buffer is smaller than the particles to draw.
    #[error("particle buffer holds {bytes} bytes, fewer than {count} particles of {stride} bytes")]
    BufferTooSmall { bytes: u64, count: u32, stride: u64 },
    /// Reading the rendered image back failed.
    #[error("reading the rendered image back failed: {0}")]
    Readback(String),
    /// The surface mesh to draw could not be made.
    #[error("surface mesh: {0}")]
    Surface(#[from] sph_wgpu::GpuSurfaceError),
    /// The surface mesh's arrays pass one storage binding, which drawing needs.
    #[error("the surface of {vertices} vertices and {triangles} triangles is too large to draw: 12 bytes each pass max_storage_buffer_binding_size ({limit} bytes); coarsen the surface's cell")]
    SurfaceTooLarge {
        vertices: u32,
        triangles: u32,
        limit: u64,
    },
}

impl Renderer {
    /// Checks that `adapter` can run the renderer.
    pub fn check_adapter(adapter: &wgpu::Adapter) -> Result<(), RenderError> {
        let caps = adapter.get_downlevel_capabilities();
        let limits = adapter.limits();
        // The surface shader reads three storage buffers in the vertex stage.
        if !caps.flags.contains(wgpu::DownlevelFlags::VERTEX_STORAGE)
            || limits.max_storage_buffers_per_shader_stage < 3
        {
            return Err(RenderError::NoVertexStorage {
                adapter: sph_wgpu::context::describe(&adapter.get_info()),
            });
        }
        Ok(())
    }

    /// Pipelines drawing into colour targets of `format` with [`DEPTH_FORMAT`] depth.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = |name: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&format!("sph.viewer.shader.{name}")),
                source: wgpu::ShaderSource::Wgsl(shaders::source(name).into()),
            })
        };
        let particles_module = module("render_particles");
        let box_module = module("render_box");
        let surface_module = module("render_surface");
        let uniform_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<ViewUniforms>() as u64),
            },
            count: None,
        };
        let storage_entry = |binding: u32, min: u64| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(min),
            },
            count: None,
        };
        let bind_layout = |label: &str, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let layout = bind_layout(
            "sph.viewer.bind_layout",
            &[
                uniform_entry,
                storage_entry(1, std::mem::size_of::<GpuParticle>() as u64),
            ],
        );
        let surface_layout = bind_layout(
            "sph.viewer.surface_layout",
            &[
                uniform_entry,
                storage_entry(1, 12),
                storage_entry(2, 12),
                storage_entry(3, 12),
            ],
        );
        let box_layout = bind_layout("sph.viewer.box_layout", &[uniform_entry]);
        let pipeline_layout = |layout: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("sph.viewer.pipeline_layout"),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            })
        };
        let pipeline = |label: &str,
                        layout: &wgpu::BindGroupLayout,
                        m: &wgpu::ShaderModule,
                        topology: wgpu::PrimitiveTopology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout(layout)),
                vertex: wgpu::VertexState {
                    module: m,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: m,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph.viewer.uniforms"),
            size: std::mem::size_of::<ViewUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let box_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sph.viewer.box_bind"),
            layout: &box_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }],
        });
        Self {
            particles: pipeline(
                "sph.viewer.particles",
                &layout,
                &particles_module,
                wgpu::PrimitiveTopology::TriangleList,
            ),
            surface: pipeline(
                "sph.viewer.surface",
                &surface_layout,
                &surface_module,
                wgpu::PrimitiveTopology::TriangleList,
            ),
            wireframe: pipeline(
                "sph.viewer.box",
                &box_layout,
                &box_module,
                wgpu::PrimitiveTopology::LineList,
            ),
            layout,
            surface_layout,
            box_bind,
            uniforms,
            format,
        }
    }

    /// The colour format this renderer draws into.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Binds the first `count` particles of `buffer` (which needs `STORAGE` usage).
    pub fn bind(
        &self,
        device: &wgpu::Device,
        buffer: &wgpu::Buffer,
        count: u32,
    ) -> Result<ParticleBinding, RenderError> {
        let stride = std::mem::size_of::<GpuParticle>() as u64;
        if buffer.size() < count as u64 * stride || count == 0 && buffer.size() < stride {
            return Err(RenderError::BufferTooSmall {
                bytes: buffer.size(),
                count,
                stride,
            });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sph.viewer.bind"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: buffer.as_entire_binding(),
                },
            ],
        });
        Ok(ParticleBinding { bind_group, count })
    }

    /// Binds a simulation's state buffer.
    pub fn bind_simulation(
        &self,
        device: &wgpu::Device,
        sim: &Simulation,
    ) -> Result<ParticleBinding, RenderError> {
        self.bind(device, sim.particle_buffer(), sim.len() as u32)
    }

    /// Binds a surface mesh left on the GPU (`GpuSurface::reconstruct_simulation_on_gpu`);
    /// its arrays are bound whole, so each must fit one storage binding.
    pub fn bind_surface(
        &self,
        device: &wgpu::Device,
        mesh: &GpuMesh<'_>,
    ) -> Result<SurfaceBinding, RenderError> {
        let limit = device.limits().max_storage_buffer_binding_size;
        let bytes = 12 * mesh.vertices.max(mesh.triangles) as u64;
        if bytes > limit {
            return Err(RenderError::SurfaceTooLarge {
                vertices: mesh.vertices,
                triangles: mesh.triangles,
                limit,
            });
        }
        fn part(binding: u32, buffer: &wgpu::Buffer, words: u64) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(4 * words.max(3)),
                }),
            }
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sph.viewer.surface_bind"),
            layout: &self.surface_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniforms.as_entire_binding(),
                },
                part(1, mesh.positions, 3 * mesh.vertices as u64),
                part(2, mesh.normals, 3 * mesh.vertices as u64),
                part(3, mesh.indices, 3 * mesh.triangles as u64),
            ],
        });
        Ok(SurfaceBinding {
            bind_group,
            triangles: mesh.triangles,
        })
    }

    /// Records a frame: clears `color` and `depth`, draws `content` (the particles of a
    /// [`ParticleBinding`], or a [`SurfaceBinding`]'s mesh) and the box. The uniforms are
    /// written through `queue`, so submit this encoder before recording the next frame with
    /// this renderer.
    pub fn draw<'a>(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        content: impl Into<Content<'a>>,
        uniforms: &ViewUniforms,
    ) {
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(uniforms));
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("sph.viewer.frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(BACKGROUND),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        match content.into() {
            Content::Particles(b) if b.count > 0 => {
                pass.set_bind_group(0, &b.bind_group, &[]);
                pass.set_pipeline(&self.particles);
                pass.draw(0..6, 0..b.count);
            }
            Content::Surface(b) if b.triangles > 0 => {
                pass.set_bind_group(0, &b.bind_group, &[]);
                pass.set_pipeline(&self.surface);
                pass.draw(0..3 * b.triangles, 0..1);
            }
            _ => {}
        }
        pass.set_bind_group(0, &self.box_bind, &[]);
        pass.set_pipeline(&self.wireframe);
        pass.draw(0..24, 0..1);
    }
}

/// A depth texture view of `width` × `height` for [`Renderer::draw`].
pub fn depth_view(device: &wgpu::Device, width: u32, height: u32) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("sph.viewer.depth"),
            size: wgpu::Extent3d {
                width: width.max(1),
                height: height.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default())
}
