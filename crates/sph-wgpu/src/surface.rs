//! The fluid's surface mesh on the GPU: the GPU twin of [`sph_core::surface::reconstruct`].
//!
//! Same grid (from [`surface_grid`]: origin a multiple of the cell, padded by R and one cell),
//! same raw iso value, same inside test (f ≥ iso), one vertex per crossed grid edge, normals
//! −∇f from central differences, the same 256-case table uploaded from
//! [`sph_core::surface::tables`]. So the mesh is the CPU's up to float rounding: the same
//! vertices and triangles (counts equal unless a field value lies within rounding of the iso
//! value), in another order (see below). Passes, all WGSL, no CPU loop over cells:
//!
//! 1. **Bounds** (`surface_bounds.wgsl`, only for a particle buffer): an exact atomic min/max
//!    of the positions; the 24 bytes come back and the grid is made from them on the CPU by
//!    the reference's own code.
//! 2. **Active bricks** (`surface_mark.wgsl`): the grid is cut into bricks of [`BRICK`]³
//!    cells; each particle flags the bricks with a cell within its reach, the flags are
//!    scanned ([`PrefixScan`]) and compacted into a list of active bricks, each given a slot.
//!    Only these bricks get memory and threads, so the work follows the fluid, not its
//!    bounding box. Their count comes back (4 bytes) to size the per-point buffers.
//! 3. **Field** (`surface_splat.wgsl`): each particle adds the metaball falloff to the points
//!    within R, as u32 fixed point through atomics. Integer sums do not depend on the order
//!    of the additions, so the field, and the whole mesh, is bitwise the same on every run
//!    (a splat of f32 atomics would not be). A gather was tried too (each particle listed
//!    with the bricks it reaches, one workgroup per brick summing its 512 points over the
//!    list, tiled through workgroup memory, no atomics on the field): the same sums, but on
//!    lavapipe 1.9× slower at 64k particles and cell 0.5 (705 against 346 ms for the field),
//!    1.2× at cell 0.25, from testing ~850 listed particles per point where ~65 reach it.
//!    The scale is the power of two that leaves room for [`FIELD_HEADROOM`] times the
//!    fluid's plateau; a sum past 2³² is reported ([`GpuSurfaceError::FieldOverflow`]),
//!    never wrapped.
//! 4. **Cells** (`surface_cells.wgsl`): every point of the active bricks counts the crossed
//!    edges it owns (+x, +y, +z) and its cell's triangles; the counts are summed per group of
//!    [`WORKGROUP`] points in workgroup memory and only the group sums are scanned, into each
//!    group's first vertex and first triangle. The totals come back (12 bytes) to size the
//!    mesh. Per point the passes keep three words (field, case and crossed edges, first
//!    vertex), and the long scans run over groups, 1/256 of the points.
//! 5. **Emission** (`surface_emit.wgsl`): each group scans its points' counts again in
//!    workgroup memory from the group's first vertex or triangle; vertices with normals go to
//!    their places; triangles find their corners by edge (lower point, axis) through the
//!    points' first vertices, so shared edges share their vertex (welded). The mesh is read
//!    back into a [`Mesh`], or left in the GPU buffers as a [`GpuMesh`] (the viewer draws it
//!    from there).
//!
//! **Windows.** The per-point arrays (three u32 per point of the active bricks) may pass the
//! device's `max_storage_buffer_binding_size` (128 MiB on lavapipe and in WebGPU's defaults:
//! 10.9M active points) while the buffers themselves fit `max_buffer_size`. The field and
//! cell passes then run over [`Window`]s, runs of slots planned by [`plan_windows`], each
//! binding the arrays' range of its own slots and their neighbours'; every window's splat
//! precedes every classification, every window's vertices every triangle, so the mesh is the
//! same bit for bit (tested). The mesh's own arrays (positions, normals, indices: 11M
//! vertices or triangles in 128 MiB) likewise: when they pass the limit, emission cuts each
//! window's slots into [`MeshWindow`]s ([`plan_mesh_windows`], from each slot's first vertex
//! and triangle, read back), each binding the arrays from its own first vertex and triangle.
//!
//! Vertices are ordered by active brick (brick index ascending), then by point within the
//! brick (x fastest), then by axis; triangles by the cell's place in the same order, then as
//! the table lists them. The CPU orders by global point index instead; both are
//! deterministic.
//!
//! Pipelines ([`SurfacePipelines`], compiled once per device) are kept apart from the
//! per-size buffers of a [`GpuSurface`], which grow when a frame needs more and are reused.
//!
//! ```no_run
//! use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
//! use sph_wgpu::{context, sph_core::scene::Scene, sph_core::surface::SurfaceParams};
//! use sph_wgpu::{Pipelines, Simulation};
//!
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     let gpu = context::create_headless()?;
//!     let pipelines = Pipelines::new(&gpu.device);
//!     let sim = Simulation::new(&gpu.device, &pipelines, &Scene::builtin("dam_break")?)?;
//!     let mut surface = GpuSurface::new(&gpu.device, &SurfacePipelines::new(&gpu.device, &pipelines));
//!     let mesh = surface.reconstruct_simulation(&gpu.device, &gpu.queue, &sim, &SurfaceParams::default())?;
//!     assert!(mesh.is_closed_manifold());
//!     Ok(())
//! }
//! ```

use crate::error::GpuError;
use crate::pipelines::{dispatch, split_groups, Pipelines, WORKGROUP};
use crate::readback::map_read_with;
use crate::scan::{entry, PrefixScan};
use crate::simulation::Simulation;
use bytemuck::{Pod, Zeroable};
use glam::{UVec3, Vec3};
use sph_core::surface::tables::{CORNERS, EDGE_KEYS, TRIANGLES};
use sph_core::surface::{surface_grid, Mesh, SampleGrid, SurfaceError, SurfaceParams};
use std::time::Instant;
use thiserror::Error;

/// Cells along each edge of a brick, the unit of the active-region compaction.
pub const BRICK: u32 = 8;
/// Grid points a brick owns (one per cell).
pub const BRICK_POINTS: u32 = BRICK * BRICK * BRICK;
/// The fixed-point field holds up to this many times the plateau of the particle lattice
/// (the field inside the fluid): room for a fluid compressed 40-fold or particles piled up.
pub const FIELD_HEADROOM: f32 = 32.0;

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
    NonFiniteParticles { count: u32, first: u32 },
    /// The summed field passed what the fixed-point sums can hold.
    #[error("the metaball field passes {limit} (its fixed-point range, {FIELD_HEADROOM} times the fluid's plateau): the particles lie far closer than the spacing given; pass their real spacing")]
    FieldOverflow { limit: f32 },
    /// The particle buffer's layout cannot be read.
    #[error("particle buffer: {0}")]
    BadBuffer(String),
}

/// The uniform block of every surface pass (WGSL `SurfaceParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSurfaceParams {
    pub origin: [f32; 3],
    pub cell: f32,
    pub dims: [u32; 3],
    pub num_particles: u32,
    pub bricks: [u32; 3],
    /// Words between two particles' positions.
    pub stride: u32,
    pub radius: f32,
    pub inv_cell: f32,
    pub inv_radius: f32,
    /// iso · plateau, in raw field units.
    pub iso: f32,
    pub to_fixed: f32,
    pub from_fixed: f32,
    pub num_active: u32,
    pub num_bricks: u32,
    /// Invocations of the splat per particle: the z-planes its reach can span.
    pub splat_planes: u32,
    /// The window's own slots (see [`Window`]).
    pub own_first: u32,
    pub own_slots: u32,
    /// The slots its per-point bindings start at and hold.
    pub bound_first: u32,
    pub bound_slots: u32,
    /// The brick z-layers of its own slots.
    pub own_bz_lo: u32,
    pub own_bz_hi: u32,
    /// The first vertex and the first triangle of the mesh's bindings (see [`MeshWindow`]).
    pub vertex_offset: u32,
    pub triangle_offset: u32,
    pub _pad: [u32; 3],
}

/// A run of active-brick slots that the field and cell passes handle in one go, when the
/// per-point arrays of all slots would pass the device's `max_storage_buffer_binding_size`.
/// The window binds those arrays from `bound_first` for `bound_slots` slots: its own and
/// every active brick next to them, so that its passes read their neighbours' values (corners,
/// gradients, the first vertex of an edge) while writing only their own. Slots are in brick
/// index order, so the neighbours of a run of slots (brick index within ±halo, halo =
/// 1 + bx + bx·by) are a run of slots too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    pub own_first: u32,
    pub own_slots: u32,
    pub bound_first: u32,
    pub bound_slots: u32,
    /// Brick z-layers of the own slots (first and last).
    pub own_bz: [u32; 2],
}

/// Cuts the active bricks (`active`: brick indices, ascending, of `bricks` bricks per axis)
/// into windows whose bound slots are at most `max_slots`, each as long as that allows.
/// `None` when even one slot's neighbours pass `max_slots`.
pub fn plan_windows(active: &[u32], bricks: UVec3, max_slots: u32) -> Option<Vec<Window>> {
    let layer = bricks.x as u64 * bricks.y as u64;
    let halo = 1 + bricks.x as u64 + layer;
    let n = active.len();
    // First slot whose brick index is at least b, and first slot past brick index b.
    let from = |b: u64| active.partition_point(|&a| (a as u64) < b);
    let past = |b: u64| active.partition_point(|&a| (a as u64) <= b);
    let mut windows = Vec::new();
    let mut s0 = 0;
    while s0 < n {
        let lo = from((active[s0] as u64).saturating_sub(halo));
        let fits = |s1: usize| past(active[s1 - 1] as u64 + halo) - lo <= max_slots as usize;
        if !fits(s0 + 1) {
            return None;
        }
        // The bound end grows with the own end: the longest run that fits, by bisection.
        let (mut ok, mut bad) = (s0 + 1, n + 1);
        while bad - ok > 1 {
            let mid = (ok + bad) / 2;
            if fits(mid) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        let s1 = ok;
        let hi = past(active[s1 - 1] as u64 + halo);
        windows.push(Window {
            own_first: s0 as u32,
            own_slots: (s1 - s0) as u32,
            bound_first: lo as u32,
            bound_slots: (hi - lo) as u32,
            own_bz: [
                (active[s0] as u64 / layer) as u32,
                (active[s1 - 1] as u64 / layer) as u32,
            ],
        });
        s0 = s1;
    }
    Some(windows)
}

/// A surface mesh in GPU buffers ([`GpuSurface::reconstruct_simulation_on_gpu`]), laid out
/// as [`Mesh`]: three f32 a vertex in `positions` \[m\] and in `normals` (outward, unit),
/// three u32 vertex numbers a triangle in `indices`, counter-clockwise seen from outside.
/// The buffers may be longer than the mesh; they have `STORAGE` usage.
#[derive(Clone, Copy, Debug)]
pub struct GpuMesh<'a> {
    pub positions: &'a wgpu::Buffer,
    pub normals: &'a wgpu::Buffer,
    pub indices: &'a wgpu::Buffer,
    pub vertices: u32,
    pub triangles: u32,
}

impl GpuMesh<'_> {
    /// The mesh copied back into a [`Mesh`] (what the `reconstruct` methods return).
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Mesh, GpuError> {
        use crate::readback::read_buffer;
        let (v, t) = (self.vertices as usize, self.triangles as usize);
        Ok(Mesh {
            positions: read_buffer(device, queue, self.positions, 0, v, "surface positions")?,
            normals: read_buffer(device, queue, self.normals, 0, v, "surface normals")?,
            indices: read_buffer(device, queue, self.indices, 0, t, "surface indices")?,
        })
    }
}

/// A run of slots whose vertices and triangles emission writes in one go. Unless the mesh's
/// own arrays (12 bytes a vertex in positions and in normals, 12 a triangle in indices) pass
/// the binding size limit, it is a whole [`Window`]; else each window's own slots are cut
/// into runs whose vertices and triangles fit, bound from `vertex_offset` and
/// `triangle_offset` (multiples of the entries that keep binding offsets aligned) for
/// `vertices` and `triangles` entries. Vertex numbers stay global, so the mesh is the same.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshWindow {
    /// The [`Window`] it lies in (its per-point bindings are that window's).
    pub window: usize,
    pub own_first: u32,
    pub own_slots: u32,
    pub vertex_offset: u32,
    pub vertices: u32,
    pub triangle_offset: u32,
    pub triangles: u32,
}

/// Cuts every window's own slots into [`MeshWindow`]s binding at most `max_entries` vertices
/// and as many triangles, offsets multiples of `step`; `vertex_base[s]` and
/// `triangle_base[s]` are slot s's first vertex and triangle, with one entry more (the
/// totals). `None` when one slot alone, with the rounding of its offsets, does not fit.
pub fn plan_mesh_windows(
    windows: &[Window],
    vertex_base: &[u32],
    triangle_base: &[u32],
    max_entries: u32,
    step: u32,
) -> Option<Vec<MeshWindow>> {
    let mut out = Vec::new();
    for (i, w) in windows.iter().enumerate() {
        let end = (w.own_first + w.own_slots) as usize;
        let mut a = w.own_first as usize;
        while a < end {
            let v0 = vertex_base[a] / step * step;
            let t0 = triangle_base[a] / step * step;
            let fits = |b: usize| {
                vertex_base[b] - v0 <= max_entries && triangle_base[b] - t0 <= max_entries
            };
            if !fits(a + 1) {
                return None;
            }
            let (mut ok, mut bad) = (a + 1, end + 1);
            while bad - ok > 1 {
                let mid = (ok + bad) / 2;
                if fits(mid) {
                    ok = mid;
                } else {
                    bad = mid;
                }
            }
            out.push(MeshWindow {
                window: i,
                own_first: a as u32,
                own_slots: (ok - a) as u32,
                vertex_offset: v0,
                vertices: vertex_base[ok] - v0,
                triangle_offset: t0,
                triangles: triangle_base[ok] - t0,
            });
            a = ok;
        }
    }
    Some(out)
}

/// The marching cubes tables as the shaders read them (WGSL `Tables`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuTables {
    /// Per case: edge numbers 4 bits each, 15 after the last (x: slots 0–7, y: 8–15), and
    /// the triangle count (z).
    pub cases: [[u32; 4]; 256],
    /// Per edge: offset of its lower point (xyz) and axis (w).
    pub edges: [[u32; 4]; 12],
    /// Per corner: offset from the cell's lowest point.
    pub corners: [[u32; 4]; 8],
}

impl GpuTables {
    /// Packs [`TRIANGLES`], [`EDGE_KEYS`] and [`CORNERS`].
    pub fn new() -> Self {
        let mut t = Self::zeroed();
        for (case, row) in TRIANGLES.iter().enumerate() {
            let mut words = [0u32; 2];
            let mut count = 0u32;
            for (slot, &e) in row.iter().enumerate() {
                let nibble = if e < 0 { 15 } else { e as u32 };
                if e >= 0 {
                    count += 1;
                }
                words[slot / 8] |= nibble << (4 * (slot % 8));
            }
            t.cases[case] = [words[0], words[1], count / 3, 0];
        }
        for (e, (off, axis)) in EDGE_KEYS.iter().enumerate() {
            t.edges[e] = [off[0], off[1], off[2], *axis as u32];
        }
        for (k, c) in CORNERS.iter().enumerate() {
            t.corners[k] = [c[0], c[1], c[2], 0];
        }
        t
    }
}

impl Default for GpuTables {
    fn default() -> Self {
        Self::new()
    }
}

/// The fixed-point scale for a plateau P: the largest power of two with
/// `FIELD_HEADROOM · P · scale ≤ 2³²`.
pub fn fixed_point_scale(plateau: f32) -> f32 {
    let max = (u32::MAX as f64 + 1.0) / (FIELD_HEADROOM as f64 * plateau.max(1.0) as f64);
    2f64.powi(max.log2().floor() as i32) as f32
}

/// The compiled surface passes, and the simulation's (for the prefix scan they share).
#[derive(Clone, Debug)]
pub struct SurfacePipelines {
    scan: Pipelines,
    bounds: wgpu::ComputePipeline,
    mark: wgpu::ComputePipeline,
    compact: wgpu::ComputePipeline,
    splat: wgpu::ComputePipeline,
    classify: wgpu::ComputePipeline,
    totals: wgpu::ComputePipeline,
    vertices: wgpu::ComputePipeline,
    triangles: wgpu::ComputePipeline,
}

impl SurfacePipelines {
    /// Compiles the surface passes for `device`; `pipelines` gives the prefix scan.
    pub fn new(device: &wgpu::Device, pipelines: &Pipelines) -> Self {
        use crate::pipelines::{compute_pipeline, shader_module};
        let module = |name: &str| shader_module(device, name);
        let pipeline =
            |m: &wgpu::ShaderModule, entry: &str| compute_pipeline(device, m, "surface.", entry);
        let bounds = module("surface_bounds");
        let mark = module("surface_mark");
        let splat = module("surface_splat");
        let cells = module("surface_cells");
        let emit = module("surface_emit");
        Self {
            scan: pipelines.clone(),
            bounds: pipeline(&bounds, "bounds_reduce"),
            mark: pipeline(&mark, "mark"),
            compact: pipeline(&mark, "compact"),
            splat: pipeline(&splat, "splat"),
            classify: pipeline(&cells, "classify"),
            totals: pipeline(&cells, "totals"),
            vertices: pipeline(&emit, "vertices"),
            triangles: pipeline(&emit, "triangles"),
        }
    }
}

/// What the last reconstruction did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceStats {
    /// The sampling grid (the CPU reference's).
    pub grid: SampleGrid,
    /// Bricks of the grid, and those near particles (the only ones that did work).
    pub bricks: u32,
    pub active_bricks: u32,
    pub vertices: u32,
    pub triangles: u32,
    /// Windows the field and cell passes ran in (1 unless the per-point arrays pass the
    /// binding size limit, see [`Window`]).
    pub windows: u32,
    /// Windows emission ran in: `windows`, unless the mesh's own arrays pass the limit too
    /// (see [`MeshWindow`]); 0 when there was nothing to emit.
    pub mesh_windows: u32,
    /// Wall time of each stage, each ending in its read-back \[ms\]: bounds (0 for
    /// positions from the CPU), active bricks, field and counts, emission with the mesh's
    /// read-back. Includes encoding and the wait, so it is what a caller waits for.
    pub stage_ms: [f64; 4],
}

/// A buffer that is replaced by a larger one when a frame needs more.
struct Grown {
    label: &'static str,
    usage: wgpu::BufferUsages,
    /// Bound in windows (ranges), so only `max_buffer_size` bounds its size.
    windowed: bool,
    buffer: Option<wgpu::Buffer>,
}

impl Grown {
    fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            label,
            usage,
            windowed: false,
            buffer: None,
        }
    }

    fn windowed(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            windowed: true,
            ..Self::new(label, usage)
        }
    }

    /// The buffer, at least `bytes` long (a quarter more when it grows, so that slowly
    /// growing frames do not reallocate every time).
    fn get(&mut self, device: &wgpu::Device, bytes: u64) -> Result<&wgpu::Buffer, GpuError> {
        let bytes = bytes.max(16).next_multiple_of(16);
        let limits = device.limits();
        let bound_whole = self.usage.contains(wgpu::BufferUsages::STORAGE) && !self.windowed;
        let limit = if bound_whole {
            limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size)
        } else {
            limits.max_buffer_size
        };
        if bytes > limit {
            return Err(GpuError::TooLarge {
                what: format!("the surface buffer {} ({bytes} bytes)", self.label),
                needed: bytes,
                limit,
                limit_name: if bound_whole {
                    "max_storage_buffer_binding_size"
                } else {
                    "max_buffer_size"
                },
            });
        }
        if self.buffer.as_ref().is_none_or(|b| b.size() < bytes) {
            let size = (bytes + bytes / 4)
                .next_multiple_of(16)
                .min(limit / 16 * 16);
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: size.max(bytes),
                usage: self.usage,
                mapped_at_creation: false,
            }));
        }
        Ok(self.buffer.as_ref().expect("made above"))
    }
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

/// Surface meshes on the GPU, with the buffers they need (grown on demand and reused).
pub struct GpuSurface {
    pipelines: SurfacePipelines,
    uniform: wgpu::Buffer,
    tables: wgpu::Buffer,
    bounds: wgpu::Buffer,
    status: wgpu::Buffer,
    positions_in: Grown,
    flags: Grown,
    offsets: Grown,
    active: Grown,
    brick_map: Grown,
    num_active: wgpu::Buffer,
    field: Grown,
    group_vertices: Grown,
    group_triangles: Grown,
    group_vertex_base: Grown,
    group_triangle_base: Grown,
    vertex_base: Grown,
    point_info: Grown,
    /// One uniform block per window of the last mesh that needed several.
    window_uniforms: Vec<wgpu::Buffer>,
    /// One uniform block per mesh window (emission), likewise.
    mesh_uniforms: Vec<wgpu::Buffer>,
    /// A binding size limit below the device's, to force windows (see `set_binding_limit`).
    binding_limit: Option<u64>,
    positions: Grown,
    normals: Grown,
    indices: Grown,
    staging: Grown,
    last: Option<SurfaceStats>,
}

const STORAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC);

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

fn small(device: &wgpu::Device, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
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
            uniform: small(
                device,
                "sph.surface.params",
                std::mem::size_of::<GpuSurfaceParams>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            tables,
            bounds: small(device, "sph.surface.bounds", 32, STORAGE),
            status: small(device, "sph.surface.status", 16, STORAGE),
            num_active: small(device, "sph.surface.num_active", 16, STORAGE),
            positions_in: Grown::new("sph.surface.positions_in", STORAGE),
            flags: Grown::new("sph.surface.brick_flags", STORAGE),
            offsets: Grown::new("sph.surface.brick_offsets", STORAGE),
            active: Grown::new("sph.surface.active_bricks", STORAGE),
            brick_map: Grown::new("sph.surface.brick_map", STORAGE),
            field: Grown::windowed("sph.surface.field", STORAGE),
            group_vertices: Grown::new("sph.surface.group_vertices", STORAGE),
            group_triangles: Grown::new("sph.surface.group_triangles", STORAGE),
            group_vertex_base: Grown::new("sph.surface.group_vertex_base", STORAGE),
            group_triangle_base: Grown::new("sph.surface.group_triangle_base", STORAGE),
            vertex_base: Grown::windowed("sph.surface.vertex_base", STORAGE),
            point_info: Grown::windowed("sph.surface.point_info", STORAGE),
            window_uniforms: Vec::new(),
            mesh_uniforms: Vec::new(),
            binding_limit: None,
            positions: Grown::windowed("sph.surface.positions", STORAGE),
            normals: Grown::windowed("sph.surface.normals", STORAGE),
            indices: Grown::windowed("sph.surface.indices", STORAGE),
            staging: Grown::new(
                "sph.surface.staging",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            last: None,
        }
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

    /// The surface of particles at `positions` \[m\] of lattice spacing `spacing` \[m\]: the
    /// GPU twin of [`sph_core::surface::reconstruct`] (same checks, same errors).
    pub fn reconstruct(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        positions: &[Vec3],
        spacing: f32,
        params: &SurfaceParams,
    ) -> Result<Mesh, GpuSurfaceError> {
        self.last = None;
        let Some(grid) = surface_grid(positions, spacing, params)? else {
            return Ok(Mesh::default());
        };
        self.mesh(
            device,
            queue,
            Input::Positions(positions),
            grid,
            spacing,
            params,
            0.0,
            true,
        )
    }

    /// The surface of `count` particles whose positions (three f32) lie `stride` bytes apart
    /// from the start of `buffer` (which needs `STORAGE` usage). The bounding box is reduced
    /// on the GPU; nothing but sizes and the mesh crosses to the CPU.
    #[allow(clippy::too_many_arguments)]
    pub fn reconstruct_buffer(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        stride: u64,
        count: u32,
        spacing: f32,
        params: &SurfaceParams,
    ) -> Result<Mesh, GpuSurfaceError> {
        self.mesh_buffer(device, queue, buffer, stride, count, spacing, params, true)
    }

    /// As [`Self::reconstruct_buffer`], but the mesh stays in GPU buffers (for drawing, or
    /// for further passes): nothing but sizes crosses to the CPU. `None` when the surface is
    /// empty. The buffers are this surface's own, valid until its next reconstruction.
    #[allow(clippy::too_many_arguments)]
    pub fn reconstruct_buffer_on_gpu(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        stride: u64,
        count: u32,
        spacing: f32,
        params: &SurfaceParams,
    ) -> Result<Option<GpuMesh<'_>>, GpuSurfaceError> {
        self.mesh_buffer(device, queue, buffer, stride, count, spacing, params, false)?;
        let Some(stats) = self.last.filter(|s| s.triangles > 0) else {
            return Ok(None);
        };
        let (Some(positions), Some(normals), Some(indices)) = (
            self.positions.buffer.as_ref(),
            self.normals.buffer.as_ref(),
            self.indices.buffer.as_ref(),
        ) else {
            unreachable!("a mesh with triangles was emitted into these buffers")
        };
        Ok(Some(GpuMesh {
            positions,
            normals,
            indices,
            vertices: stats.vertices,
            triangles: stats.triangles,
        }))
    }

    /// [`Self::reconstruct_buffer_on_gpu`] of a simulation's particles, at its spacing.
    pub fn reconstruct_simulation_on_gpu(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        sim: &Simulation,
        params: &SurfaceParams,
    ) -> Result<Option<GpuMesh<'_>>, GpuSurfaceError> {
        self.reconstruct_buffer_on_gpu(
            device,
            queue,
            sim.particle_buffer(),
            std::mem::size_of::<crate::GpuParticle>() as u64,
            sim.len() as u32,
            sim.params().spacing,
            params,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn mesh_buffer(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        stride: u64,
        count: u32,
        spacing: f32,
        params: &SurfaceParams,
        read_back: bool,
    ) -> Result<Mesh, GpuSurfaceError> {
        self.last = None;
        if stride < 12 || !stride.is_multiple_of(4) {
            return Err(GpuSurfaceError::BadBuffer(format!(
                "stride {stride} bytes: needs a multiple of 4, at least 12"
            )));
        }
        let need = (count as u64).saturating_sub(1) * stride + 12;
        if count > 0 && buffer.size() < need {
            return Err(GpuSurfaceError::BadBuffer(format!(
                "{count} particles {stride} bytes apart need {need} bytes, the buffer has {}",
                buffer.size()
            )));
        }
        params.validate()?;
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(SurfaceError::Spacing(spacing).into());
        }
        if count == 0 {
            return Ok(Mesh::default());
        }
        let stride = (stride / 4) as u32;
        let t = Instant::now();
        let (lo, hi) = self.bounds(device, queue, buffer, stride, count)?;
        let bounds_ms = t.elapsed().as_secs_f64() * 1e3;
        // The grid depends on the positions only through their box, so this is the grid
        // the CPU reference makes from all of them.
        let grid = surface_grid(&[lo, hi], spacing, params)?.expect("two positions");
        self.mesh(
            device,
            queue,
            Input::Buffer {
                buffer,
                stride,
                count,
            },
            grid,
            spacing,
            params,
            bounds_ms,
            read_back,
        )
    }

    /// The surface of a simulation's particles at its current step, at its spacing, read
    /// straight from [`Simulation::particle_buffer`].
    pub fn reconstruct_simulation(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        sim: &Simulation,
        params: &SurfaceParams,
    ) -> Result<Mesh, GpuSurfaceError> {
        self.reconstruct_buffer(
            device,
            queue,
            sim.particle_buffer(),
            std::mem::size_of::<crate::GpuParticle>() as u64,
            sim.len() as u32,
            sim.params().spacing,
            params,
        )
    }

    fn groups(device: &wgpu::Device, what: &str, threads: u64) -> Result<[u32; 3], GpuError> {
        let max = device.limits().max_compute_workgroups_per_dimension;
        let groups = threads.div_ceil(WORKGROUP as u64);
        u32::try_from(groups)
            .ok()
            .and_then(|g| split_groups(g, max))
            .ok_or_else(|| GpuError::TooLarge {
                what: format!("the surface pass {what} ({threads} invocations)"),
                needed: groups,
                limit: max as u64 * max as u64,
                limit_name: "max_compute_workgroups_per_dimension²",
            })
    }

    fn bind(
        device: &wgpu::Device,
        pipeline: &wgpu::ComputePipeline,
        label: &str,
        entries: &[(u32, &wgpu::Buffer)],
    ) -> wgpu::BindGroup {
        let entries: Vec<_> = entries.iter().map(|&(b, buf)| entry(b, buf)).collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    }

    /// As [`Self::bind`], with the `ranged` buffers bound at (offset, size) bytes.
    fn bind_ranged(
        device: &wgpu::Device,
        pipeline: &wgpu::ComputePipeline,
        label: &str,
        whole: &[(u32, &wgpu::Buffer)],
        ranged: &[(u32, &wgpu::Buffer)],
        (offset, size): (u64, u64),
    ) -> wgpu::BindGroup {
        let mut entries: Vec<_> = whole.iter().map(|&(b, buf)| entry(b, buf)).collect();
        entries.extend(
            ranged
                .iter()
                .map(|&(binding, buffer)| wgpu::BindGroupEntry {
                    binding,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer,
                        offset,
                        size: std::num::NonZeroU64::new(size),
                    }),
                }),
        );
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    }

    /// A bind group of (binding, buffer, offset, size) parts, each bound at its range.
    fn bind_parts(
        device: &wgpu::Device,
        pipeline: &wgpu::ComputePipeline,
        label: &str,
        parts: &[(u32, wgpu::Buffer, u64, u64)],
    ) -> wgpu::BindGroup {
        let entries: Vec<_> = parts
            .iter()
            .map(|(binding, buffer, offset, size)| wgpu::BindGroupEntry {
                binding: *binding,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: *offset,
                    size: std::num::NonZeroU64::new(*size),
                }),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    }

    /// Copies `parts` (buffer, bytes from its start) into the staging buffer, submits `enc`,
    /// and returns each part's words.
    fn finish_and_read(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        enc: wgpu::CommandEncoder,
        parts: &[(&wgpu::Buffer, u64)],
        what: &'static str,
    ) -> Result<Vec<Vec<u32>>, GpuError> {
        self.finish_and_read_with(device, queue, enc, parts, what, |bytes| {
            bytes
                .iter()
                .map(|b| bytemuck::pod_collect_to_vec(b))
                .collect()
        })
    }

    /// As [`Self::finish_and_read`], but hands each part's mapped bytes to `f`.
    fn finish_and_read_with<R>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut enc: wgpu::CommandEncoder,
        parts: &[(&wgpu::Buffer, u64)],
        what: &'static str,
        f: impl FnOnce(Vec<&[u8]>) -> R,
    ) -> Result<R, GpuError> {
        let total: u64 = parts.iter().map(|p| p.1).sum();
        let staging = self.staging.get(device, total)?.clone();
        let mut at = 0;
        for &(buf, bytes) in parts {
            if bytes > 0 {
                enc.copy_buffer_to_buffer(buf, 0, &staging, at, bytes);
            }
            at += bytes;
        }
        queue.submit([enc.finish()]);
        map_read_with(device, &staging, total, what, |view| {
            let mut rest = view;
            let split = parts
                .iter()
                .map(|&(_, bytes)| {
                    let (part, tail) = rest.split_at(bytes as usize);
                    rest = tail;
                    part
                })
                .collect();
            f(split)
        })
    }

    fn write_params(&self, queue: &wgpu::Queue, p: &GpuSurfaceParams) {
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(p));
    }

    /// The exact bounding box of the positions in `buffer`.
    fn bounds(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        stride: u32,
        count: u32,
    ) -> Result<(Vec3, Vec3), GpuSurfaceError> {
        self.write_params(
            queue,
            &GpuSurfaceParams {
                num_particles: count,
                stride,
                ..Default::default()
            },
        );
        let init: [u32; 8] = [u32::MAX, u32::MAX, u32::MAX, 0, 0, 0, 0, u32::MAX];
        queue.write_buffer(&self.bounds, 0, bytemuck::cast_slice(&init));
        let p = &self.pipelines;
        let groups = Self::groups(device, "bounds", count as u64)?;
        let bg = Self::bind(
            device,
            &p.bounds,
            "sph.surface.bounds",
            &[(0, &self.uniform), (1, buffer), (2, &self.bounds)],
        );
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.bounds"),
                timestamp_writes: None,
            });
            dispatch(&mut pass, &p.bounds, &bg, groups);
        }
        let bounds = self.bounds.clone();
        let w = self.finish_and_read(device, queue, enc, &[(&bounds, 32)], "surface bounds")?;
        let w = &w[0];
        if w[6] > 0 {
            return Err(GpuSurfaceError::NonFiniteParticles {
                count: w[6],
                first: w[7],
            });
        }
        let decode = |k: u32| {
            f32::from_bits(if k & 0x8000_0000 != 0 {
                k & 0x7fff_ffff
            } else {
                !k
            })
        };
        Ok((
            Vec3::new(decode(w[0]), decode(w[1]), decode(w[2])),
            Vec3::new(decode(w[3]), decode(w[4]), decode(w[5])),
        ))
    }

    #[allow(clippy::too_many_arguments)]
    /// The passes, and the mesh read back unless `read_back` is false (then it stays in
    /// `positions`, `normals`, `indices`, and an empty mesh is returned).
    #[allow(clippy::too_many_arguments)]
    fn mesh(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        input: Input<'_>,
        grid: SampleGrid,
        spacing: f32,
        params: &SurfaceParams,
        bounds_ms: f64,
        read_back: bool,
    ) -> Result<Mesh, GpuSurfaceError> {
        let mut clock = Instant::now();
        let mut lap = || {
            let ms = clock.elapsed().as_secs_f64() * 1e3;
            clock = Instant::now();
            ms
        };
        if grid.dims.min_element() < 2 {
            return Ok(Mesh::default());
        }
        let (particles, stride, count) = match input {
            Input::Positions(pos) => {
                let bytes = std::mem::size_of_val(pos) as u64;
                let buf = self.positions_in.get(device, bytes)?.clone();
                queue.write_buffer(&buf, 0, bytemuck::cast_slice(pos));
                (buf, 3, pos.len() as u32)
            }
            Input::Buffer {
                buffer,
                stride,
                count,
            } => (buffer.clone(), stride, count),
        };
        let bricks = (grid.dims - UVec3::ONE).map(|c| c.div_ceil(BRICK));
        let num_bricks = bricks.x as u64 * bricks.y as u64 * bricks.z as u64;
        let num_bricks = u32::try_from(num_bricks).map_err(|_| GpuError::TooLarge {
            what: format!("the surface grid's bricks ({bricks})"),
            needed: num_bricks,
            limit: u32::MAX as u64,
            limit_name: "u32 indices",
        })?;
        let radius = params.radius * spacing;
        let plateau = params.plateau();
        let to_fixed = fixed_point_scale(plateau);
        // Points within R of a coordinate along one axis: at most floor(2R/cell) + 1; one more
        // against rounding (an idle invocation costs nothing).
        let splat_planes = (2.0 * radius as f64 / grid.cell as f64).floor() as u32 + 2;
        let mut gp = GpuSurfaceParams {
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
            splat_planes,
            ..Default::default()
        };
        self.write_params(queue, &gp);
        let p = self.pipelines.clone();
        let particle_groups = Self::groups(device, "mark", count as u64)?;
        let splat_groups = Self::groups(device, "splat", count as u64 * splat_planes as u64)?;

        // Active bricks.
        let brick_bytes = 4 * num_bricks as u64;
        let flags = self.flags.get(device, brick_bytes)?.clone();
        let offsets = self.offsets.get(device, brick_bytes)?.clone();
        let active = self.active.get(device, brick_bytes)?.clone();
        let brick_map = self.brick_map.get(device, brick_bytes)?.clone();
        let scan = PrefixScan::new(device, &p.scan, &flags, &offsets, num_bricks)?;
        let mark = Self::bind(
            device,
            &p.mark,
            "sph.surface.mark",
            &[(0, &self.uniform), (1, &particles), (2, &flags)],
        );
        let compact = Self::bind(
            device,
            &p.compact,
            "sph.surface.compact",
            &[
                (0, &self.uniform),
                (2, &flags),
                (3, &offsets),
                (4, &active),
                (5, &brick_map),
                (6, &self.num_active),
            ],
        );
        let mut enc = device.create_command_encoder(&Default::default());
        enc.clear_buffer(&flags, 0, Some(brick_bytes.next_multiple_of(4)));
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.bricks"),
                timestamp_writes: None,
            });
            dispatch(&mut pass, &p.mark, &mark, particle_groups);
            scan.record(&p.scan, &mut pass);
            let g = Self::groups(device, "compact", num_bricks as u64)?;
            dispatch(&mut pass, &p.compact, &compact, g);
        }
        let num_active_buf = self.num_active.clone();
        let w = self.finish_and_read(
            device,
            queue,
            enc,
            &[(&num_active_buf, 4)],
            "surface active bricks",
        )?;
        let num_active = w[0][0];
        let mut stats = SurfaceStats {
            grid,
            bricks: num_bricks,
            active_bricks: num_active,
            vertices: 0,
            triangles: 0,
            windows: 0,
            mesh_windows: 0,
            stage_ms: [bounds_ms, lap(), 0.0, 0.0],
        };
        if num_active == 0 {
            self.last = Some(stats);
            return Ok(Mesh::default());
        }

        // Field, classification, scans.
        gp.num_active = num_active;
        gp.own_slots = num_active;
        gp.bound_slots = num_active;
        gp.own_bz_hi = u32::MAX;
        self.write_params(queue, &gp);
        let points = num_active as u64 * BRICK_POINTS as u64;
        let points_u32 = u32::try_from(points).map_err(|_| GpuError::TooLarge {
            what: format!("the surface's active points ({points})"),
            needed: points,
            limit: u32::MAX as u64,
            limit_name: "u32 indices",
        })?;
        let point_bytes = 4 * points;
        let slot_bytes = 4 * BRICK_POINTS as u64;
        let binding_limit = self.binding_limit(device);
        let windows = if point_bytes <= binding_limit {
            vec![Window {
                own_first: 0,
                own_slots: num_active,
                bound_first: 0,
                bound_slots: num_active,
                own_bz: [0, u32::MAX],
            }]
        } else {
            let enc = device.create_command_encoder(&Default::default());
            let active_list = self.finish_and_read(
                device,
                queue,
                enc,
                &[(&active, 4 * num_active as u64)],
                "surface active list",
            )?;
            let max_slots = (binding_limit / slot_bytes).min(u32::MAX as u64) as u32;
            plan_windows(&active_list[0], bricks, max_slots).ok_or_else(|| {
                GpuError::TooLarge {
                    what: format!(
                        "one window of the surface's active bricks with its neighbours ({bricks} bricks, {num_active} active)"
                    ),
                    needed: point_bytes,
                    limit: binding_limit,
                    limit_name: "max_storage_buffer_binding_size",
                }
            })?
        };
        stats.windows = windows.len() as u32;
        let field = self.field.get(device, point_bytes)?.clone();
        let info = self.point_info.get(device, point_bytes)?.clone();
        let vbase = self.vertex_base.get(device, point_bytes)?.clone();
        // Counts and offsets per group of WORKGROUP points (surface_cells.wgsl), with one
        // entry more, a 0 count, whose offset is the total.
        let groups = points_u32.div_ceil(WORKGROUP) + 1;
        let group_bytes = 4 * groups as u64;
        let gverts = self.group_vertices.get(device, group_bytes)?.clone();
        let gtris = self.group_triangles.get(device, group_bytes)?.clone();
        let gvbase = self.group_vertex_base.get(device, group_bytes)?.clone();
        let gtbase = self.group_triangle_base.get(device, group_bytes)?.clone();
        let vscan = PrefixScan::new(device, &p.scan, &gverts, &gvbase, groups)?;
        let tscan = PrefixScan::new(device, &p.scan, &gtris, &gtbase, groups)?;
        // One uniform block per window; the bind groups of its passes see the per-point
        // arrays from its first bound slot on.
        while self.window_uniforms.len() < windows.len() {
            self.window_uniforms.push(small(
                device,
                "sph.surface.window_params",
                std::mem::size_of::<GpuSurfaceParams>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ));
        }
        let uniforms: Vec<wgpu::Buffer> = self.window_uniforms[..windows.len()].to_vec();
        for (w, u) in windows.iter().zip(&uniforms) {
            let wp = GpuSurfaceParams {
                own_first: w.own_first,
                own_slots: w.own_slots,
                bound_first: w.bound_first,
                bound_slots: w.bound_slots,
                own_bz_lo: w.own_bz[0],
                own_bz_hi: w.own_bz[1],
                ..gp
            };
            queue.write_buffer(u, 0, bytemuck::bytes_of(&wp));
        }
        let ranges: Vec<(u64, u64)> = windows
            .iter()
            .map(|w| {
                (
                    w.bound_first as u64 * slot_bytes,
                    w.bound_slots as u64 * slot_bytes,
                )
            })
            .collect();
        let tables = self.tables.clone();
        let status = self.status.clone();
        let per_window = |pipeline: &wgpu::ComputePipeline,
                          label: &str,
                          whole: &[(u32, &wgpu::Buffer)],
                          ranged: &[(u32, &wgpu::Buffer)]|
         -> Vec<wgpu::BindGroup> {
            uniforms
                .iter()
                .zip(&ranges)
                .map(|(u, &range)| {
                    let mut all = vec![(0, u)];
                    all.extend_from_slice(whole);
                    Self::bind_ranged(device, pipeline, label, &all, ranged, range)
                })
                .collect()
        };
        let splat = per_window(
            &p.splat,
            "sph.surface.splat",
            &[(1, &particles), (2, &brick_map), (4, &status)],
            &[(3, &field)],
        );
        let field_whole = [(1, &brick_map), (2, &active), (4, &tables)];
        let mut whole = field_whole.to_vec();
        whole.extend([(5, &gverts), (6, &gtris)]);
        let classify = per_window(
            &p.classify,
            "sph.surface.classify",
            &whole,
            &[(3, &field), (10, &info)],
        );
        let totals = Self::bind(
            device,
            &p.totals,
            "sph.surface.totals",
            &[
                (0, &self.uniform),
                (7, &gvbase),
                (8, &gtbase),
                (9, &self.status),
            ],
        );
        let own_groups =
            |w: &Window| Self::groups(device, "classify", w.own_slots as u64 * BRICK_POINTS as u64);
        let mut enc = device.create_command_encoder(&Default::default());
        enc.clear_buffer(&field, 0, Some(point_bytes));
        // Classification writes every count but the extra last one.
        enc.clear_buffer(&gverts, group_bytes - 4, Some(4));
        enc.clear_buffer(&gtris, group_bytes - 4, Some(4));
        enc.clear_buffer(&self.status, 0, None);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.field"),
                timestamp_writes: None,
            });
            // Every window's field before any classification: a window's corners and
            // gradients reach into its neighbours'.
            for bg in &splat {
                dispatch(&mut pass, &p.splat, bg, splat_groups);
            }
            for (w, bg) in windows.iter().zip(&classify) {
                dispatch(&mut pass, &p.classify, bg, own_groups(w)?);
            }
            vscan.record(&p.scan, &mut pass);
            tscan.record(&p.scan, &mut pass);
            dispatch(&mut pass, &p.totals, &totals, [1, 1, 1]);
        }
        let w = self.finish_and_read(device, queue, enc, &[(&status, 16)], "surface totals")?;
        let [nv, nt, overflow, _] = w[0][..] else {
            unreachable!("16 bytes read")
        };
        if overflow != 0 {
            return Err(GpuSurfaceError::FieldOverflow {
                limit: (u32::MAX as f64 / to_fixed as f64) as f32,
            });
        }
        stats.vertices = nv;
        stats.triangles = nt;
        stats.stage_ms[2] = lap();
        if nt == 0 && nv == 0 {
            self.last = Some(stats);
            return Ok(Mesh::default());
        }

        // Emission.
        let vbytes = 12 * nv as u64;
        let tbytes = 12 * nt as u64;
        let positions = self.positions.get(device, vbytes)?.clone();
        let normals = self.normals.get(device, vbytes)?.clone();
        let indices = self.indices.get(device, tbytes)?.clone();
        let mesh_windows: Vec<MeshWindow> = if vbytes.max(tbytes) <= binding_limit {
            windows
                .iter()
                .enumerate()
                .map(|(i, w)| MeshWindow {
                    window: i,
                    own_first: w.own_first,
                    own_slots: w.own_slots,
                    vertex_offset: 0,
                    vertices: nv,
                    triangle_offset: 0,
                    triangles: nt,
                })
                .collect()
        } else {
            // Each slot's first vertex and triangle, from the group scans.
            let enc = device.create_command_encoder(&Default::default());
            let bases = self.finish_and_read(
                device,
                queue,
                enc,
                &[(&gvbase, group_bytes), (&gtbase, group_bytes)],
                "surface group bases",
            )?;
            let per_slot = (BRICK_POINTS / WORKGROUP) as usize;
            let by_slot = |g: &[u32]| -> Vec<u32> {
                (0..=num_active as usize).map(|s| g[s * per_slot]).collect()
            };
            let align = device.limits().min_storage_buffer_offset_alignment;
            let step = align / gcd(12, align);
            let max_entries = (binding_limit / 12).min(u32::MAX as u64) as u32;
            plan_mesh_windows(
                &windows,
                &by_slot(&bases[0]),
                &by_slot(&bases[1]),
                max_entries,
                step,
            )
            .ok_or_else(|| GpuError::TooLarge {
                what: format!(
                    "one brick's share of the surface mesh's vertices or triangles ({nv} vertices, {nt} triangles in all)"
                ),
                needed: vbytes.max(tbytes),
                limit: binding_limit,
                limit_name: "max_storage_buffer_binding_size",
            })?
        };
        stats.mesh_windows = mesh_windows.len() as u32;
        while self.mesh_uniforms.len() < mesh_windows.len() {
            self.mesh_uniforms.push(small(
                device,
                "sph.surface.mesh_window_params",
                std::mem::size_of::<GpuSurfaceParams>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ));
        }
        let mesh_uniforms: Vec<wgpu::Buffer> = self.mesh_uniforms[..mesh_windows.len()].to_vec();
        for (mw, u) in mesh_windows.iter().zip(&mesh_uniforms) {
            let w = &windows[mw.window];
            let wp = GpuSurfaceParams {
                own_first: mw.own_first,
                own_slots: mw.own_slots,
                bound_first: w.bound_first,
                bound_slots: w.bound_slots,
                own_bz_lo: w.own_bz[0],
                own_bz_hi: w.own_bz[1],
                vertex_offset: mw.vertex_offset,
                triangle_offset: mw.triangle_offset,
                ..gp
            };
            queue.write_buffer(u, 0, bytemuck::bytes_of(&wp));
        }
        // Per mesh window: the per-point arrays of its window, the mesh's arrays from its
        // offsets; none when it has nothing to write.
        let part = |binding: u32, buffer: &wgpu::Buffer, (offset, size): (u64, u64)| {
            (binding, buffer.clone(), offset, size)
        };
        let whole =
            |binding: u32, buffer: &wgpu::Buffer| (binding, buffer.clone(), 0, buffer.size());
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for (mw, u) in mesh_windows.iter().zip(&mesh_uniforms) {
            let range = ranges[mw.window];
            vertices.push((mw.vertices > 0).then(|| {
                let out = (12 * mw.vertex_offset as u64, 12 * mw.vertices as u64);
                Self::bind_parts(
                    device,
                    &p.vertices,
                    "sph.surface.vertices",
                    &[
                        whole(0, u),
                        whole(1, &brick_map),
                        whole(2, &active),
                        whole(6, &gvbase),
                        part(3, &field, range),
                        part(5, &vbase, range),
                        part(10, &info, range),
                        part(7, &positions, out),
                        part(8, &normals, out),
                    ],
                )
            }));
            triangles.push((mw.triangles > 0).then(|| {
                let out = (12 * mw.triangle_offset as u64, 12 * mw.triangles as u64);
                Self::bind_parts(
                    device,
                    &p.triangles,
                    "sph.surface.triangles",
                    &[
                        whole(0, u),
                        whole(1, &brick_map),
                        whole(2, &active),
                        whole(4, &tables),
                        whole(11, &gtbase),
                        part(5, &vbase, range),
                        part(10, &info, range),
                        part(9, &indices, out),
                    ],
                )
            }));
        }
        let mesh_groups = |mw: &MeshWindow| {
            Self::groups(
                device,
                "emission",
                mw.own_slots as u64 * BRICK_POINTS as u64,
            )
        };
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.emit"),
                timestamp_writes: None,
            });
            // Every window's first vertices before any triangle: corners on a neighbour's
            // edges read its first vertex.
            for (mw, bg) in mesh_windows.iter().zip(&vertices) {
                if let Some(bg) = bg {
                    dispatch(&mut pass, &p.vertices, bg, mesh_groups(mw)?);
                }
            }
            for (mw, bg) in mesh_windows.iter().zip(&triangles) {
                if let Some(bg) = bg {
                    dispatch(&mut pass, &p.triangles, bg, mesh_groups(mw)?);
                }
            }
        }
        if !read_back {
            queue.submit([enc.finish()]);
            stats.stage_ms[3] = lap();
            self.last = Some(stats);
            return Ok(Mesh::default());
        }
        let mesh = self.finish_and_read_with(
            device,
            queue,
            enc,
            &[(&positions, vbytes), (&normals, vbytes), (&indices, tbytes)],
            "surface mesh",
            |p| Mesh {
                positions: bytemuck::pod_collect_to_vec(p[0]),
                normals: bytemuck::pod_collect_to_vec(p[1]),
                indices: bytemuck::pod_collect_to_vec(p[2]),
            },
        )?;
        stats.stage_ms[3] = lap();
        self.last = Some(stats);
        Ok(mesh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Windows cover the slots once, in order, each bound run holding its own slots and every
    /// active brick within the halo of them, within the limit; too small a limit is `None`.
    #[test]
    fn windows_partition_the_slots_and_bind_every_neighbour() {
        let bricks = UVec3::new(7, 5, 40);
        let total = bricks.x * bricks.y * bricks.z;
        let halo = 1 + bricks.x + bricks.x * bricks.y;
        // A deterministic, uneven set of active bricks: dense layers, sparse layers, gaps.
        let mut state = 12345u64;
        let active: Vec<u32> = (0..total)
            .filter(|&b| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let layer = b / (bricks.x * bricks.y);
                let keep = if layer % 9 < 4 { 90 } else { 25 };
                ((state >> 33) % 100) < keep && layer % 13 != 5
            })
            .collect();
        for max_slots in [40u32, 77, 150, 1000, u32::MAX] {
            let Some(windows) = plan_windows(&active, bricks, max_slots) else {
                assert!(max_slots < 150, "{max_slots} slots refused");
                continue;
            };
            let mut next = 0;
            for w in &windows {
                assert_eq!(w.own_first, next);
                assert!(w.own_slots > 0 && w.bound_slots <= max_slots);
                let own = w.own_first..w.own_first + w.own_slots;
                let bound = w.bound_first..w.bound_first + w.bound_slots;
                assert!(bound.start <= own.start && own.end <= bound.end);
                for s in own.clone() {
                    for (t, &b) in active.iter().enumerate() {
                        if b.abs_diff(active[s as usize]) <= halo {
                            assert!(bound.contains(&(t as u32)), "slot {t} unbound");
                        }
                    }
                }
                let layer = bricks.x * bricks.y;
                assert_eq!(w.own_bz[0], active[own.start as usize] / layer);
                assert_eq!(w.own_bz[1], active[own.end as usize - 1] / layer);
                next = own.end;
            }
            assert_eq!(next as usize, active.len());
            if max_slots == u32::MAX {
                assert_eq!(windows.len(), 1);
            }
        }
        assert!(plan_windows(&active, bricks, 10).is_none());
    }

    /// Mesh windows cover each window's own slots in order, bind every vertex and triangle of
    /// their slots from aligned offsets, within the limit, each as long as the limit allows.
    #[test]
    fn mesh_windows_cover_every_vertex_and_triangle_within_the_limit() {
        // Uneven counts per slot: empty runs (inside or outside the fluid), dense surfaces.
        let slots = 300usize;
        let mut state = 99u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        let (mut vb, mut tb) = (vec![0u32], vec![0u32]);
        for s in 0..slots {
            let (v, t) = if s % 37 < 9 {
                (0, 0)
            } else {
                let v = next() % 700;
                (v, 2 * v + next() % 50)
            };
            vb.push(vb[s] + v);
            tb.push(tb[s] + t);
        }
        let windows: Vec<Window> = [(0u32, 120u32), (120, 1), (121, 179)]
            .iter()
            .map(|&(f, n)| Window {
                own_first: f,
                own_slots: n,
                bound_first: f.saturating_sub(3),
                bound_slots: n + 6,
                own_bz: [0, 0],
            })
            .collect();
        for (max, step) in [(3000u32, 64u32), (5000, 64), (20_000, 1), (u32::MAX, 64)] {
            let mws = plan_mesh_windows(&windows, &vb, &tb, max, step).unwrap();
            let mut slot = 0;
            for (i, mw) in mws.iter().enumerate() {
                assert_eq!(mw.own_first, slot, "{max}: in order");
                let w = &windows[mw.window];
                let (a, b) = (
                    mw.own_first as usize,
                    (mw.own_first + mw.own_slots) as usize,
                );
                assert!(w.own_first as usize <= a && b <= (w.own_first + w.own_slots) as usize);
                assert_eq!(mw.vertex_offset % step, 0);
                assert_eq!(mw.triangle_offset % step, 0);
                assert!(mw.vertex_offset <= vb[a] && vb[b] == mw.vertex_offset + mw.vertices);
                assert!(mw.triangle_offset <= tb[a] && tb[b] == mw.triangle_offset + mw.triangles);
                assert!(mw.vertices <= max && mw.triangles <= max);
                // As long as it can be: one slot more would pass the limit or the window.
                let last_of_window = mws.get(i + 1).is_none_or(|n| n.window != mw.window);
                if !last_of_window {
                    assert!(
                        vb[b + 1] - mw.vertex_offset > max || tb[b + 1] - mw.triangle_offset > max,
                        "{max}: mesh window {i} could hold one slot more"
                    );
                }
                slot = b as u32;
            }
            assert_eq!(slot as usize, slots);
            if max == u32::MAX {
                assert_eq!(mws.len(), windows.len());
            } else {
                assert!(
                    mws.len() > windows.len(),
                    "{max}: {} mesh windows",
                    mws.len()
                );
            }
        }
        // A slot of 1 400 triangles does not fit 1 000.
        assert!(plan_mesh_windows(&windows, &vb, &tb, 1000, 64).is_none());
    }
}
