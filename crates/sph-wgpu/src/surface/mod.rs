//! The fluid's surface mesh on the GPU: the GPU twin of [`sph_core::surface::reconstruct`].
//!
//! Same grid (from [`surface_grid`](sph_core::surface::surface_grid): origin a multiple of the cell, padded by R and one cell),
//! same raw iso value, same inside test (f ≥ iso), one vertex per crossed grid edge, normals
//! −∇f from central differences, the same 256-case table uploaded from
//! [`sph_core::surface::tables`]. So the mesh is the CPU's up to float rounding: the same
//! vertices and triangles (counts equal unless a field value lies within rounding of the iso
//! value), in another order (see below). All WGSL, no CPU loop over cells, in five stages
//! (six with the anisotropic kernel), each one name: `shaders/surface_<stage>.wgsl`,
//! `surface/<stage>.rs` here (its pipelines, buffers, bindings and dispatch sizes) and a CPU
//! twin in `sph_core::surface` that takes and returns the same buffers
//! ([`GpuSurface::read_stages`] reads them for the tests):
//!
//! | stage | shader | here | CPU twin | comes back, staged | in one submission |
//! |---|---|---|---|---|---|
//! | 1. bounds (particles in a GPU buffer only) | `surface_bounds.wgsl` | `bounds.rs` | `surface::bounds` | the box, 32 bytes | the same (its own submission) |
//! | 1a. anisotropic kernel only: neighbour cells, ellipsoids | `surface_neighbours.wgsl`, `surface_ellipsoids.wgsl` | `anisotropy.rs` | `surface::NeighbourCells`, `surface::ellipsoids` | nothing | nothing |
//! | 2. active bricks | `surface_bricks.wgsl` | `bricks.rs` | `surface::bricks` | their count, 4 bytes | nothing: `frame_args` sizes 3–4 |
//! | 3. field (anisotropic: ellipsoids, keep balls) | `surface_field.wgsl`, `surface_keep.wgsl` | `field.rs` | `surface::brick_field` (`brick_ellipsoid_field`, `brick_keep`) | (with 4) | nothing |
//! | 4. cells: cases, counts, scans | `surface_cells.wgsl` | `cells.rs` | `surface::cells` | mesh size, overflow: 16 bytes | nothing: `mesh_args` sizes 5 |
//! | 5. emission | `surface_emit.wgsl` | `emit.rs` | `surface::marching_cubes` | the mesh, or nothing | the status block (32 bytes), with the mesh unless it stays on the GPU |
//!
//! Two ways through them. On the staged path every stage ends in one submission whose few
//! words come back to size the next (stages 3 and 4 share a compute pass), and `windows.rs`
//! plans how stages 3–5 keep to the device's largest storage binding ([`Window`],
//! [`MeshWindow`]). A frame that fits the sizes kept from the last one, with a quarter of
//! headroom, in one window, takes the one-submission path instead (`fast.rs`): stages 1a–5
//! in one command buffer, sized on the GPU by `surface_args.wgsl` ([`args`]: indirect
//! dispatches, overflow words), one read-back at the end; a frame past a capacity is meshed
//! again on the staged path. The mesh is the same bit for bit (tested);
//! [`SurfaceStats::submissions`] and [`SurfaceStats::read_backs`] count what each frame did.
//! `params.rs` holds the uniform block and the tables all passes read; `buffers.rs` the
//! growing buffers, bindings and read-backs they share. `GpuSurface::mesh` (private;
//! `mod.rs`) runs the stages in order.
//!
//! Vertices are ordered by active brick (brick index ascending), then by point within the
//! brick (x fastest), then by axis; triangles by the cell's place in the same order, then as
//! the table lists them. The CPU orders by global point index instead; both are
//! deterministic.
//!
//! Pipelines ([`SurfacePipelines`], compiled once per device) are kept apart from the
//! per-size buffers of a [`GpuSurface`], which grow when a frame needs more and are reused.
//!
//! Runs on lavapipe too:
//!
//! ```
//! use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
//! use sph_wgpu::{context, sph_core::scene::Scene, sph_core::surface::SurfaceParams};
//! use sph_wgpu::{Pipelines, Simulation};
//!
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     let gpu = context::create_headless()?;
//!     let pipelines = Pipelines::new(&gpu.device)?;
//!     let scene = Scene::builtin("dam_break")?.with_particles(2000);
//!     let sim = Simulation::new(&gpu.device, &pipelines, &scene)?;
//!     let mut surface = GpuSurface::new(&gpu.device, &SurfacePipelines::new(&gpu.device, &pipelines)?);
//!     let mesh = surface.reconstruct_simulation(&gpu.device, &gpu.queue, &sim, &SurfaceParams::default())?;
//!     assert!(mesh.is_closed_manifold());
//!     Ok(())
//! }
//! ```

mod anisotropy;
mod api;
pub mod args;
mod bounds;
mod bricks;
mod buffers;
mod cells;
mod emit;
mod fast;
mod field;
mod inspect;
mod params;
mod windows;

pub use anisotropy::GpuAnisoParams;
pub use api::GpuMesh;
pub use args::GpuFastCaps;
pub use bricks::{BRICK, BRICK_POINTS};
pub use field::{fixed_point_scale, FIELD_HEADROOM};
pub use inspect::StageBuffers;
pub use params::{GpuSurfaceParams, GpuTables};
pub use windows::{plan_mesh_windows, plan_windows, MeshWindow, Window};

use crate::error::GpuError;
use crate::pipelines::Pipelines;
use anisotropy::{AnisoPipelines, Anisotropy};
use args::{Args, ArgsPipelines, Capacities};
use bounds::{Bounds, BoundsPipelines};
use bricks::{ActiveList, BrickPipelines, Bricks};
use buffers::{groups, small, uniform_block, Grown, Staging, Traffic, UniformPool, STORAGE};
use cells::{CellInputs, CellPass, CellPipelines, Cells};
use emit::{Emit, EmitInputs, EmitPipelines};
use field::{Field, FieldPipelines, Splat};
use glam::{UVec3, Vec3};
use sph_core::surface::bricks::brick_dims;
use sph_core::surface::{Mesh, SampleGrid, SurfaceError, SurfaceKernel, SurfaceParams};
use std::time::Instant;
use thiserror::Error;
use windows::BoundWindow;

/// A GPU reconstruction that cannot be done.
#[derive(Debug, Error)]
pub enum GpuSurfaceError {
    /// Parameters, spacing or grid size refused (the CPU reference's checks).
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    /// A buffer or dispatch past the device's limits, or a failed read-back.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// Positions that are NaN or infinite in the particle buffer.
    #[error(
        "{count} particles have non-finite positions (the first is particle {first} of the buffer)"
    )]
    NonFiniteParticles {
        /// Particles with a non-finite position.
        count: u32,
        /// The first of them.
        first: u32,
    },
    /// The summed field passed what the fixed-point sums can hold.
    #[error("the metaball field passes {limit} (its fixed-point range, {FIELD_HEADROOM} times the fluid's plateau): the particles lie far closer than the spacing given; pass their real spacing")]
    FieldOverflow {
        /// The largest field value the fixed-point sums hold.
        limit: f32,
    },
    /// The particle buffer's layout cannot be read.
    #[error("particle buffer: {0}")]
    BadBuffer(String),
}

/// The compiled surface passes, stage by stage, and the simulation's (for the prefix scan
/// they share).
#[derive(Clone, Debug)]
pub struct SurfacePipelines {
    scan: Pipelines,
    bounds: BoundsPipelines,
    bricks: BrickPipelines,
    field: FieldPipelines,
    cells: CellPipelines,
    emit: EmitPipelines,
    aniso: AnisoPipelines,
    args: ArgsPipelines,
}

impl SurfacePipelines {
    /// Compiles the surface passes for `device`; `pipelines` gives the prefix scan. A device
    /// below what the mesher's shaders need ([`crate::required_limits`]: 8 storage buffers in
    /// a stage, one more than the downlevel limit of 4) gets [`GpuError::LimitTooLow`],
    /// naming the limit, before anything is compiled.
    pub fn new(device: &wgpu::Device, pipelines: &Pipelines) -> Result<Self, GpuError> {
        crate::requirements::check(&device.limits(), crate::requirements::surface_needs())?;
        Ok(Self {
            scan: pipelines.clone(),
            bounds: BoundsPipelines::new(device),
            bricks: BrickPipelines::new(device),
            field: FieldPipelines::new(device),
            cells: CellPipelines::new(device),
            emit: EmitPipelines::new(device),
            aniso: AnisoPipelines::new(device),
            args: ArgsPipelines::new(device),
        })
    }
}

/// What the last reconstruction did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceStats {
    /// The sampling grid (the CPU reference's).
    pub grid: SampleGrid,
    /// Bricks of the grid, and those near particles (the only ones that did work).
    pub bricks: u32,
    /// Bricks near particles.
    pub active_bricks: u32,
    /// Vertices of the mesh.
    pub vertices: u32,
    /// Triangles of the mesh.
    pub triangles: u32,
    /// Windows the field and cell passes ran in (1 unless the per-point arrays pass the
    /// binding size limit, see [`Window`]).
    pub windows: u32,
    /// Windows emission ran in: `windows`, unless the mesh's own arrays pass the limit too
    /// (see [`MeshWindow`]); 0 when there was nothing to emit.
    pub mesh_windows: u32,
    /// Wall time of each stage, each ending in its read-back \[ms\]: bounds (0 for
    /// positions from the CPU), active bricks, field and counts, emission with the mesh's
    /// read-back. Includes encoding and the wait, so it is what a caller waits for. In one
    /// submission (`one_submission`) stages 1a–5 are one wait, all of it in the last entry
    /// (the second and third are 0).
    pub stage_ms: [f64; 4],
    /// Wall time of the anisotropic kernel's neighbour cells and ellipsoids \[ms\] (0 for
    /// the isotropic kernel, and in one submission), before the active bricks; its keep
    /// step is part of the field's.
    pub anisotropy_ms: f64,
    /// Whether the mesh came from one submission (the frame fit the capacities kept from
    /// the last one, see [`args`]); false on the staged path, where every stage ends in a
    /// read-back that sizes the next.
    pub one_submission: bool,
    /// Command buffers submitted for this mesh, the bounds stage's and any attempt in one
    /// submission that overflowed included.
    pub submissions: u32,
    /// Waits for the GPU's results (each a mapped read-back), likewise.
    pub read_backs: u32,
    /// GPU time of each pass of the one submission \[ms\], by timestamps read back with the
    /// status block: the anisotropic kernel's ellipsoids (0 for the isotropic kernel), the
    /// active bricks, field and cells (with the sizing passes), emission. `None` on the
    /// staged path, or on a device without `TIMESTAMP_QUERY`.
    pub gpu_stage_ms: Option<[f64; 4]>,
}

/// The particles to mesh.
enum Input<'a> {
    /// Positions uploaded from the CPU (the grid is known).
    Positions(&'a [Vec3]),
    /// `count` positions in a GPU buffer, `stride` words apart.
    Buffer {
        buffer: &'a wgpu::Buffer,
        stride: u32,
        count: u32,
    },
}

/// The buffers every stage reads.
struct Common {
    /// The frame's [`GpuSurfaceParams`] (one window, or none yet).
    uniform: wgpu::Buffer,
    /// [`GpuTables`].
    tables: wgpu::Buffer,
    /// Vertices, triangles, the field's overflow word, unused.
    status: wgpu::Buffer,
    /// Positions uploaded from the CPU.
    positions_in: Grown,
    staging: Staging,
}

/// Surface meshes on the GPU, with the buffers they need (grown on demand and reused): the
/// buffers of each stage, the per-window uniform blocks, and what the last mesh did.
pub struct GpuSurface {
    pipelines: SurfacePipelines,
    common: Common,
    bounds: Bounds,
    bricks: Bricks,
    field: Field,
    cells: Cells,
    emit: Emit,
    aniso: Anisotropy,
    /// One uniform block per window of the last mesh that needed several.
    window_uniforms: UniformPool,
    /// One uniform block per mesh window (emission), likewise.
    mesh_uniforms: UniformPool,
    /// A binding size limit below the device's, to force windows (see `set_binding_limit`).
    binding_limit: Option<u64>,
    /// The one-submission path's buffers and what it may size them to: the last frame's
    /// needs with headroom (`None` before a first frame).
    args: Args,
    capacities: Option<Capacities>,
    /// Whether frames that fit the capacities run in one submission (see
    /// `set_one_submission`).
    one_submission: bool,
    /// The one submission's pass timestamps, made at its first use (inner `None` on a
    /// device without `TIMESTAMP_QUERY`).
    pass_times: Option<Option<fast::PassTimes>>,
    last: Option<SurfaceStats>,
}

/// Milliseconds since the last lap.
struct Laps(Instant);

impl Laps {
    fn lap(&mut self) -> f64 {
        let ms = self.0.elapsed().as_secs_f64() * 1e3;
        self.0 = Instant::now();
        ms
    }
}

/// A count as u32, or the limit it passes.
fn u32_count(what: impl FnOnce() -> String, n: u64) -> Result<u32, GpuError> {
    u32::try_from(n).map_err(|_| GpuError::TooLarge {
        what: what(),
        needed: n,
        limit: u32::MAX as u64,
        limit_name: "u32 indices",
    })
}

/// The frame's parameters before the active bricks are known.
fn frame_params(
    grid: &SampleGrid,
    params: &SurfaceParams,
    spacing: f32,
    stride: u32,
    count: u32,
) -> Result<GpuSurfaceParams, GpuError> {
    let bricks = brick_dims(grid);
    let num_bricks = bricks.x as u64 * bricks.y as u64 * bricks.z as u64;
    let num_bricks = u32_count(
        || format!("the surface grid's bricks ({bricks})"),
        num_bricks,
    )?;
    let radius = params.radius * spacing;
    let to_fixed = params.to_fixed();
    Ok(GpuSurfaceParams {
        origin: grid.origin.to_array(),
        cell: grid.cell,
        dims: grid.dims.to_array(),
        num_particles: count,
        bricks: bricks.to_array(),
        stride,
        radius,
        inv_cell: 1.0 / grid.cell,
        inv_radius: 1.0 / radius,
        iso: params.raw_iso(),
        to_fixed,
        from_fixed: 1.0 / to_fixed,
        num_active: 0,
        num_bricks,
        splat_planes: field::splat_planes(params.reach() * spacing, grid.cell),
        reach: params.reach() * spacing,
        ..Default::default()
    })
}

impl GpuSurface {
    /// Buffers for meshing on `device` with `pipelines` (made there).
    pub fn new(device: &wgpu::Device, pipelines: &SurfacePipelines) -> Self {
        use wgpu::util::DeviceExt;
        let tables = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sph.surface.tables"),
            contents: bytemuck::bytes_of(&GpuTables::new()),
            usage: wgpu::BufferUsages::STORAGE,
        });
        Self {
            pipelines: pipelines.clone(),
            common: Common {
                uniform: uniform_block(device, "sph.surface.params"),
                tables,
                status: small(device, "sph.surface.status", 16, STORAGE),
                positions_in: Grown::storage("sph.surface.positions_in"),
                staging: Staging::new(),
            },
            bounds: Bounds::new(device),
            bricks: Bricks::new(device),
            field: Field::new(),
            cells: Cells::new(),
            emit: Emit::new(),
            aniso: Anisotropy::new(device),
            window_uniforms: UniformPool::new("sph.surface.window_params"),
            mesh_uniforms: UniformPool::new("sph.surface.mesh_window_params"),
            binding_limit: None,
            args: Args::new(device),
            capacities: None,
            one_submission: true,
            pass_times: None,
            last: None,
        }
    }

    /// Whether a frame that fits the sizes kept from the last one (with a quarter of
    /// headroom, in one window) is meshed in one submission, sized on the GPU, with one
    /// read-back at the end (on by default); off, every frame takes the staged path, each
    /// stage ending in a read-back that sizes the next. The mesh is the same bit for bit
    /// (tested); this is for tests and benchmarks.
    pub fn set_one_submission(&mut self, on: bool) {
        self.one_submission = on;
    }

    /// Forgets the last reconstruction's stats and counts, before a new one.
    fn begin(&mut self) {
        self.last = None;
        self.common.staging.1 = Traffic::default();
    }

    /// What the last successful reconstruction did (`None` before one, or when it had no
    /// particle).
    pub fn last_stats(&self) -> Option<SurfaceStats> {
        self.last
    }

    /// Treats `bytes` (or the device's limit, if lower) as the largest storage binding, so
    /// that the per-point arrays are bound in windows sooner; `None` restores the device's
    /// `max_storage_buffer_binding_size`. The mesh is the same either way (tested); this is
    /// for tests, and to keep to a limit that another part of a program has to respect.
    pub fn set_binding_limit(&mut self, bytes: Option<u64>) {
        self.binding_limit = bytes;
    }

    fn binding_limit(&self, device: &wgpu::Device) -> u64 {
        let device_limit = device.limits().max_storage_buffer_binding_size;
        self.binding_limit
            .map_or(device_limit, |b| b.min(device_limit))
    }

    fn write_params(&self, queue: &wgpu::Queue, p: &GpuSurfaceParams) {
        queue.write_buffer(&self.common.uniform, 0, bytemuck::bytes_of(p));
    }

    /// The stages in order, and the mesh read back unless `read_back` is false (then it
    /// stays in emission's buffers, and an empty mesh is returned). `bounds` is the
    /// particles' box (exact: the anisotropic kernel's neighbour cells are made from it).
    #[allow(clippy::too_many_arguments)]
    fn mesh(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        input: Input<'_>,
        bounds: (Vec3, Vec3),
        grid: SampleGrid,
        spacing: f32,
        params: &SurfaceParams,
        bounds_ms: f64,
        read_back: bool,
    ) -> Result<Mesh, GpuSurfaceError> {
        let mut laps = Laps(Instant::now());
        self.aniso.reset();
        if grid.dims.min_element() < 2 {
            return Ok(Mesh::default());
        }
        let (particles, stride, count) = self.particles(device, queue, input)?;
        let mut gp = frame_params(&grid, params, spacing, stride, count)?;
        self.write_params(queue, &gp);
        let particle_groups = groups(device, "mark", count as u64)?;
        let splat_groups = field::splat_groups(device, count, gp.splat_planes)?;
        let mut stats = SurfaceStats {
            grid,
            bricks: gp.num_bricks,
            active_bricks: 0,
            vertices: 0,
            triangles: 0,
            windows: 0,
            mesh_windows: 0,
            stage_ms: [bounds_ms, 0.0, 0.0, 0.0],
            anisotropy_ms: 0.0,
            one_submission: false,
            submissions: 0,
            read_backs: 0,
            gpu_stage_ms: None,
        };
        let aniso = match params.kernel {
            SurfaceKernel::Isotropic => None,
            SurfaceKernel::Anisotropic => {
                Some(GpuAnisoParams::new(params, spacing, bounds.0, bounds.1))
            }
        };
        if let Some(caps) = self.fast_capacities(device, &gp) {
            let r = self.one_submission(
                device,
                queue,
                &particles,
                count,
                &gp,
                aniso.as_ref(),
                caps,
                (particle_groups, splat_groups),
                read_back,
            )?;
            if r.totals[2] != 0 {
                return Err(GpuSurfaceError::FieldOverflow {
                    limit: (u32::MAX as f64 / gp.to_fixed as f64) as f32,
                });
            }
            if !r.words.slot_overflow && !r.words.mesh_overflow {
                let active = r.words.num_active;
                let [nv, nt, _] = r.totals;
                stats.active_bricks = active;
                stats.vertices = nv;
                stats.triangles = nt;
                stats.windows = (active > 0) as u32;
                stats.mesh_windows = (nv > 0 || nt > 0) as u32;
                stats.stage_ms[3] = laps.lap();
                stats.one_submission = true;
                stats.gpu_stage_ms = r.gpu_ms;
                return self.finish(stats, r.mesh.unwrap_or_default());
            }
            // Past a capacity: the staged path sizes this frame exactly (and the next
            // frame's capacities from it). The uniform block holds the GPU's copy.
            self.write_params(queue, &gp);
        }
        let ellipsoids = match &aniso {
            None => None,
            Some(ap) => {
                let mut enc = device.create_command_encoder(&Default::default());
                let e = self.aniso.record(
                    device,
                    queue,
                    &mut enc,
                    None,
                    &self.pipelines.aniso,
                    &self.pipelines.scan,
                    &self.common.uniform,
                    &particles,
                    count,
                    ap,
                )?;
                // Waited for, so that the stage can be timed.
                self.common.staging.submit(queue, enc);
                crate::readback::poll(device, "surface anisotropy")?;
                stats.anisotropy_ms = laps.lap();
                Some(e)
            }
        };
        let splat = match &ellipsoids {
            None => Splat::Spheres(&particles),
            Some(e) => Splat::Ellipsoids(e),
        };

        let list = self.bricks.run(
            device,
            queue,
            &self.pipelines.bricks,
            &self.pipelines.scan,
            &self.common.uniform,
            &mut self.common.staging,
            &particles,
            particle_groups,
            gp.num_bricks,
        )?;
        stats.active_bricks = list.num_active;
        stats.stage_ms[1] = laps.lap();
        if list.num_active == 0 {
            return self.finish(stats, Mesh::default());
        }

        gp.num_active = list.num_active;
        gp.own_slots = list.num_active;
        gp.bound_slots = list.num_active;
        gp.own_bz_hi = u32::MAX;
        self.write_params(queue, &gp);
        let windows = self.find_windows(device, queue, &list, UVec3::from_array(gp.bricks))?;
        stats.windows = windows.len() as u32;
        let bound = self.bind_windows(device, queue, &gp, &windows)?;
        let counted = self.field_and_cells(device, queue, splat, &list, &bound, splat_groups)?;
        let [nv, nt, overflow, _] = counted.totals;
        if overflow != 0 {
            return Err(GpuSurfaceError::FieldOverflow {
                limit: (u32::MAX as f64 / gp.to_fixed as f64) as f32,
            });
        }
        stats.vertices = nv;
        stats.triangles = nt;
        stats.stage_ms[2] = laps.lap();
        if nt == 0 && nv == 0 {
            return self.finish(stats, Mesh::default());
        }

        let (mesh, mesh_windows) =
            self.emission(device, queue, &gp, &list, &windows, &counted, read_back)?;
        stats.mesh_windows = mesh_windows;
        stats.stage_ms[3] = laps.lap();
        self.finish(stats, mesh)
    }

    /// Records what the mesh did (with this reconstruction's submissions and read-backs),
    /// and sizes the next frame's one submission from it.
    fn finish(&mut self, mut stats: SurfaceStats, mesh: Mesh) -> Result<Mesh, GpuSurfaceError> {
        let traffic = self.common.staging.1;
        stats.submissions = traffic.submissions;
        stats.read_backs = traffic.read_backs;
        self.capacities = Some(Capacities::after(
            stats.active_bricks,
            stats.vertices,
            stats.triangles,
        ));
        self.last = Some(stats);
        Ok(mesh)
    }

    /// The particle buffer, its stride in words and the particle count; positions from the
    /// CPU are uploaded packed.
    fn particles(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        input: Input<'_>,
    ) -> Result<(wgpu::Buffer, u32, u32), GpuError> {
        Ok(match input {
            Input::Positions(pos) => {
                let bytes = std::mem::size_of_val(pos) as u64;
                let buf = self.common.positions_in.get_owned(device, bytes)?;
                queue.write_buffer(&buf, 0, bytemuck::cast_slice(pos));
                (buf, 3, pos.len() as u32)
            }
            Input::Buffer {
                buffer,
                stride,
                count,
            } => (buffer.clone(), stride, count),
        })
    }

    /// Stages 3 and 4 in one compute pass and one submission: every window's splat, then
    /// every window's classification, the group scans and the totals, which come back.
    fn field_and_cells(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        splat: Splat<'_>,
        list: &ActiveList,
        windows: &[BoundWindow],
        splat_groups: [u32; 3],
    ) -> Result<Counted, GpuError> {
        let points = list.num_active * BRICK_POINTS;
        let (p, c) = (&self.pipelines, &self.common);
        let field = self.field.prepare(
            device,
            &p.field,
            windows,
            4 * points as u64,
            splat,
            &list.brick_map,
            &c.status,
            splat_groups,
        )?;
        let cells = self.cells.prepare(
            device,
            &p.cells,
            &p.scan,
            windows,
            points,
            &CellInputs {
                uniform: &c.uniform,
                brick_map: &list.brick_map,
                active: &list.active,
                tables: &c.tables,
                field: &field.values,
                status: &c.status,
            },
        )?;
        let mut enc = device.create_command_encoder(&Default::default());
        field.clear(&mut enc);
        cells.clear(&mut enc);
        enc.clear_buffer(&c.status, 0, None);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.field"),
                timestamp_writes: None,
            });
            field.record(&p.field, &mut pass);
            cells.record(&p.cells, &p.scan, &mut pass);
        }
        let status = c.status.clone();
        let w = self
            .common
            .staging
            .read(device, queue, enc, &[(&status, 16)], "surface totals")?;
        Ok(Counted {
            totals: w[0][..].try_into().expect("16 bytes read"),
            cells,
            field: field.values,
        })
    }

    /// Stage 5: emission over the mesh windows (one submission), and the mesh read back
    /// unless `read_back` is false.
    #[allow(clippy::too_many_arguments)]
    fn emission(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        gp: &GpuSurfaceParams,
        list: &ActiveList,
        windows: &[Window],
        counted: &Counted,
        read_back: bool,
    ) -> Result<(Mesh, u32), GpuError> {
        let [nv, nt, ..] = counted.totals;
        let mesh = self.emit.mesh_buffers(device, nv, nt)?;
        let mesh_windows =
            self.find_mesh_windows(device, queue, windows, &counted.cells, nv, nt)?;
        let bound = self.bind_mesh_windows(device, queue, gp, windows, &mesh_windows)?;
        let cells = &counted.cells;
        let mut enc = device.create_command_encoder(&Default::default());
        self.emit.record(
            device,
            &self.pipelines.emit,
            &mut enc,
            &bound,
            counted.field.size(),
            &EmitInputs {
                brick_map: &list.brick_map,
                active: &list.active,
                tables: &self.common.tables,
                field: &counted.field,
                point_info: &cells.point_info,
                group_vertex_base: &cells.group_vertex_base,
                group_triangle_base: &cells.group_triangle_base,
            },
            &mesh,
            None,
            None,
        )?;
        if !read_back {
            self.common.staging.submit(queue, enc);
            return Ok((Mesh::default(), bound.len() as u32));
        }
        let (vbytes, tbytes) = (12 * nv as u64, 12 * nt as u64);
        let m = self.common.staging.read_with(
            device,
            queue,
            enc,
            &[
                (&mesh.positions, vbytes),
                (&mesh.normals, vbytes),
                (&mesh.indices, tbytes),
            ],
            "surface mesh",
            |p| Mesh {
                positions: bytemuck::pod_collect_to_vec(p[0]),
                normals: bytemuck::pod_collect_to_vec(p[1]),
                indices: bytemuck::pod_collect_to_vec(p[2]),
            },
        )?;
        Ok((m, bound.len() as u32))
    }
}

/// The field and the cell stage's buffers of a frame, with the totals that came back:
/// vertices, triangles, the field's overflow word, unused.
struct Counted {
    totals: [u32; 4],
    cells: CellPass,
    field: wgpu::Buffer,
}
