//! Draws a particle buffer ([`sph_wgpu::GpuParticle`]s, e.g. [`sph_wgpu::Simulation::particle_buffer`])
//! into any colour + depth view: ray-cast sphere impostors (`shaders/render_particles.wgsl`,
//! which reads the buffer as storage in the vertex stage, so the frame costs no copy) and the
//! box's wireframe (`shaders/render_box.wgsl`). Or, instead of the particles, the surface
//! mesh that the GPU surface passes left in their buffers ([`sph_wgpu::GpuMesh`],
//! `shaders/render_surface.wgsl`, which pulls its vertices from them: no copy either). Each
//! frame's camera, box and colours reach all three shaders in one uniform block
//! ([`ViewUniforms`]).

use crate::obstacles::{BodyDraw, ObstacleMeshes};
use crate::shaders;
use crate::view::ViewUniforms;
use encase::ShaderType;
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

/// Vertices drawn per particle: its quad as two triangles (WGSL `QUAD_VERTICES` in
/// `render_particles.wgsl`, the length of its corner table; `tests/shaders.rs` holds the two
/// equal).
pub const QUAD_VERTICES: u32 = 6;

/// Vertices drawn for the box: its twelve edges as line ends (WGSL `BOX_LINE_VERTICES` in
/// `render_box.wgsl`, the length of its table of ends).
pub const BOX_LINE_VERTICES: u32 = 24;

/// Bytes of one element of a surface mesh's arrays as `render_surface.wgsl` reads them: a
/// vertex's position or normal (3 × f32) or a triangle's corners (3 × u32).
const MESH_ELEMENT_BYTES: u64 = 12;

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

impl<'a> Content<'a> {
    /// This content with the scene's mesh obstacles around it.
    pub fn with_obstacles(self, obstacles: Option<&'a ObstacleBinding>) -> Drawn<'a> {
        Drawn {
            content: self,
            obstacles,
        }
    }
}

/// Everything a frame draws in the box: its content and, where the scene has them, the mesh
/// obstacles (at the pose their [`ObstacleMeshes`] holds).
#[derive(Clone, Copy, Debug)]
pub struct Drawn<'a> {
    pub content: Content<'a>,
    pub obstacles: Option<&'a ObstacleBinding>,
}

impl<'a, T: Into<Content<'a>>> From<T> for Drawn<'a> {
    fn from(content: T) -> Self {
        content.into().with_obstacles(None)
    }
}

/// A scene's [`ObstacleMeshes`] bound for drawing.
#[derive(Debug)]
pub struct ObstacleBinding {
    bind_group: wgpu::BindGroup,
    /// Per body: first corner, corner count, opaque.
    ranges: Vec<(u32, u32, bool)>,
}

/// The compiled render pipelines and the uniform buffer; one per target format.
#[derive(Debug)]
pub struct Renderer {
    particles: wgpu::RenderPipeline,
    surface: wgpu::RenderPipeline,
    wireframe: wgpu::RenderPipeline,
    /// Mesh obstacles: opaque, and see-through (blended, no depth write, drawn last).
    obstacles: wgpu::RenderPipeline,
    obstacles_see_through: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    surface_layout: wgpu::BindGroupLayout,
    obstacle_layout: wgpu::BindGroupLayout,
    /// The box's bind group: the uniforms alone.
    box_bind: wgpu::BindGroup,
    uniforms: wgpu::Buffer,
    format: wgpu::TextureFormat,
    early_depth: bool,
}

/// What the renderer needs that not every adapter has.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The particle and surface shaders read their storage buffers in the vertex stage (the
    /// surface shader three of them).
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

    /// Pipelines drawing into colour targets of `format` with [`DEPTH_FORMAT`] depth; the
    /// particles' depth is tested before their fragment stage where the device has
    /// [`wgpu::Features::SHADER_EARLY_DEPTH_TEST`] (see [`Renderer::early_depth`]).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let early = device
            .features()
            .contains(wgpu::Features::SHADER_EARLY_DEPTH_TEST);
        Self::with_early_depth(device, format, early)
    }

    /// [`Renderer::new`], with the particles' early depth test on or off (on needs the
    /// device feature [`wgpu::Features::SHADER_EARLY_DEPTH_TEST`]). Both draw the same
    /// picture; on, a particle hidden behind nearer ones costs no fragment shading.
    pub fn with_early_depth(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        early: bool,
    ) -> Self {
        use wgpu::PrimitiveTopology::{LineList, TriangleList};
        let layouts = BindLayouts::new(device);
        let pipeline = |label: &str, layout: &wgpu::BindGroupLayout, shader: &str, topology| {
            let module = if early && shader == "render_particles" {
                module_from(device, shader, &early_depth_source(shaders::source(shader)))
            } else {
                shader_module(device, shader)
            };
            render_pipeline(device, format, label, layout, &module, topology, None)
        };
        let obstacle_module = shader_module(device, "render_obstacles");
        let obstacle_pipeline = |label: &str, blend| {
            let l = &layouts.obstacles;
            render_pipeline(
                device,
                format,
                label,
                l,
                &obstacle_module,
                TriangleList,
                blend,
            )
        };
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph.viewer.uniforms"),
            size: ViewUniforms::min_size().get(),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let box_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sph.viewer.box_bind"),
            layout: &layouts.wireframe,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }],
        });
        Self {
            particles: pipeline(
                "sph.viewer.particles",
                &layouts.particles,
                "render_particles",
                TriangleList,
            ),
            surface: pipeline(
                "sph.viewer.surface",
                &layouts.surface,
                "render_surface",
                TriangleList,
            ),
            wireframe: pipeline("sph.viewer.box", &layouts.wireframe, "render_box", LineList),
            obstacles: obstacle_pipeline("sph.viewer.obstacles", None),
            obstacles_see_through: obstacle_pipeline(
                "sph.viewer.obstacles.see_through",
                Some(wgpu::BlendState::ALPHA_BLENDING),
            ),
            layout: layouts.particles,
            surface_layout: layouts.surface,
            obstacle_layout: layouts.obstacles,
            box_bind,
            uniforms,
            format,
            early_depth: early,
        }
    }

    /// Whether the particles' depth test runs before their fragment stage.
    pub fn early_depth(&self) -> bool {
        self.early_depth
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
        let bytes = MESH_ELEMENT_BYTES * mesh.vertices.max(mesh.triangles) as u64;
        if bytes > limit {
            return Err(RenderError::SurfaceTooLarge {
                vertices: mesh.vertices,
                triangles: mesh.triangles,
                limit,
            });
        }
        // An empty mesh is still bound with one element each: bindings cannot be empty.
        fn part(binding: u32, buffer: &wgpu::Buffer, elements: u32) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(MESH_ELEMENT_BYTES * elements.max(1) as u64),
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
                part(1, mesh.positions, mesh.vertices),
                part(2, mesh.normals, mesh.vertices),
                part(3, mesh.indices, mesh.triangles),
            ],
        });
        Ok(SurfaceBinding {
            bind_group,
            triangles: mesh.triangles,
        })
    }

    /// Binds a scene's mesh obstacles (drawn at the pose [`ObstacleMeshes::set_time`] last
    /// wrote).
    pub fn bind_obstacles(
        &self,
        device: &wgpu::Device,
        meshes: &ObstacleMeshes,
    ) -> ObstacleBinding {
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sph.viewer.obstacle_bind"),
            layout: &self.obstacle_layout,
            entries: &[
                entry(0, &self.uniforms),
                entry(1, &meshes.positions),
                entry(2, &meshes.indices),
                entry(3, &meshes.poses),
            ],
        });
        ObstacleBinding {
            bind_group,
            ranges: meshes.ranges.clone(),
        }
    }

    /// Records a frame: clears `color` and `depth`, draws `content` (the particles of a
    /// [`ParticleBinding`], or a [`SurfaceBinding`]'s mesh; with [`Content::with_obstacles`],
    /// the mesh obstacles too: opaque ones, then see-through ones) and the box. The uniforms
    /// are written through `queue`, so submit this encoder before recording the next frame
    /// with this renderer.
    pub fn draw<'a>(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        content: impl Into<Drawn<'a>>,
        uniforms: &ViewUniforms,
    ) {
        queue.write_buffer(&self.uniforms, 0, &uniforms.to_bytes());
        let mut pass = begin_frame(encoder, color, depth);
        let Drawn { content, obstacles } = content.into();
        match content {
            Content::Particles(b) if b.count > 0 => {
                pass.set_bind_group(0, &b.bind_group, &[]);
                pass.set_pipeline(&self.particles);
                pass.draw(0..QUAD_VERTICES, 0..b.count);
            }
            Content::Surface(b) if b.triangles > 0 => {
                pass.set_bind_group(0, &b.bind_group, &[]);
                pass.set_pipeline(&self.surface);
                pass.draw(0..3 * b.triangles, 0..1);
            }
            _ => {}
        }
        if let Some(o) = obstacles {
            pass.set_bind_group(0, &o.bind_group, &[]);
            // See-through bodies last: they blend over whatever is behind them, and write
            // no depth, so the water inside a container stays visible through both its walls.
            for (opaque, pipeline) in [
                (true, &self.obstacles),
                (false, &self.obstacles_see_through),
            ] {
                pass.set_pipeline(pipeline);
                for (body, &(first, corners, o)) in o.ranges.iter().enumerate() {
                    if o == opaque {
                        let b = body as u32;
                        pass.draw(first..first + corners, b..b + 1);
                    }
                }
            }
        }
        pass.set_bind_group(0, &self.box_bind, &[]);
        pass.set_pipeline(&self.wireframe);
        pass.draw(0..BOX_LINE_VERTICES, 0..1);
    }
}

/// The bind group layouts of the three pipelines: the uniforms at binding 0 for all, then what
/// each draws from.
struct BindLayouts {
    /// The particle buffer.
    particles: wgpu::BindGroupLayout,
    /// The mesh's positions, normals and triangles.
    surface: wgpu::BindGroupLayout,
    /// The box: the uniforms alone.
    wireframe: wgpu::BindGroupLayout,
    /// The obstacles' positions, triangles and poses (the poses read by both stages).
    obstacles: wgpu::BindGroupLayout,
}

impl BindLayouts {
    fn new(device: &wgpu::Device) -> Self {
        let layout = |label: &str, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let particle_bytes = std::mem::size_of::<GpuParticle>() as u64;
        Self {
            particles: layout(
                "sph.viewer.bind_layout",
                &[uniform_entry(), storage_entry(1, particle_bytes)],
            ),
            surface: layout(
                "sph.viewer.surface_layout",
                &[
                    uniform_entry(),
                    storage_entry(1, MESH_ELEMENT_BYTES),
                    storage_entry(2, MESH_ELEMENT_BYTES),
                    storage_entry(3, MESH_ELEMENT_BYTES),
                ],
            ),
            wireframe: layout("sph.viewer.box_layout", &[uniform_entry()]),
            obstacles: layout(
                "sph.viewer.obstacle_layout",
                &[
                    uniform_entry(),
                    storage_entry(1, 12),
                    storage_entry(2, 12),
                    wgpu::BindGroupLayoutEntry {
                        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                        ..storage_entry(3, std::mem::size_of::<BodyDraw>() as u64)
                    },
                ],
            ),
        }
    }
}

/// Binding 0 of every render shader: the [`ViewUniforms`] block.
fn uniform_entry() -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: Some(ViewUniforms::min_size()),
        },
        count: None,
    }
}

/// A read-only storage buffer the vertex stage pulls from, of at least `min` bytes.
fn storage_entry(binding: u32, min: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(min),
        },
        count: None,
    }
}

fn shader_module(device: &wgpu::Device, name: &str) -> wgpu::ShaderModule {
    module_from(device, name, shaders::source(name))
}

fn module_from(device: &wgpu::Device, name: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&format!("sph.viewer.shader.{name}")),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// The particle shader with its fragment entry marked for an early depth test with
/// conservative depth: the ray-cast sphere's depth is never nearer than the quad's
/// (`render_particles.wgsl` puts the quad at the sphere's nearest point), so a fragment that
/// fails the test before shading would fail it after. The attribute needs a device feature,
/// so the file holds the plain entry and this adds the mark.
pub fn early_depth_source(source: &str) -> String {
    const ENTRY: &str = "@fragment\nfn fs_main(";
    assert_eq!(
        source.matches(ENTRY).count(),
        1,
        "render_particles.wgsl has one fragment entry, fs_main"
    );
    source.replace(ENTRY, &format!("@early_depth_test(greater_equal)\n{ENTRY}"))
}

/// A pipeline of `module`'s `vs_main` and `fs_main`, drawing `topology` into a `format`
/// target, depth-tested; opaque and writing depth, or blended by `blend` without writing it.
fn render_pipeline(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    module: &wgpu::ShaderModule,
    topology: wgpu::PrimitiveTopology,
    blend: Option<wgpu::BlendState>,
) -> wgpu::RenderPipeline {
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("sph.viewer.pipeline_layout"),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module,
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
            // A blended (see-through) surface lets what lies behind it show, drawn or not yet.
            depth_write_enabled: Some(blend.is_none()),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The frame's render pass: colour cleared to [`BACKGROUND`], depth cleared to the far plane
/// and discarded at the end (nothing reads it after the frame).
fn begin_frame<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    color: &wgpu::TextureView,
    depth: &wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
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
    })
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
