//! The anisotropic kernel (Yu & Turk 2013; CPU reference [`sph_core::surface::anisotropy`]),
//! a stage before the active bricks, and its two additions to the field stage:
//!
//! | pass | shader | CPU twin |
//! |---|---|---|
//! | neighbour cells: `count`, scan, `scatter`, `sort` | `surface_neighbours.wgsl` | [`NeighbourCells`](sph_core::surface::NeighbourCells) |
//! | each particle's ellipsoid | `surface_ellipsoids.wgsl` | [`ellipsoids`](sph_core::surface::ellipsoids) |
//! | (field) the ellipsoids splatted | `surface_field.wgsl`, `splat_ellipsoids` | [`brick_ellipsoid_field`](sph_core::surface::brick_ellipsoid_field) |
//! | (field) the keep step's balls, then splatted | `surface_keep.wgsl` | [`brick_keep`](sph_core::surface::brick_keep) |
//!
//! The neighbour cells are the CPU's ([`NeighbourGrid::around`] of the particles' box, which
//! the bounds stage gives exactly), each cell's particles in ascending order, and the
//! ellipsoid pass repeats the CPU's sums and Jacobi sweeps in the same f32 expression order,
//! so the ellipsoids are the CPU reference's bit for bit (on lavapipe; tested). The field
//! then is the fixed-point twin's; the mesh the CPU reference's up to the fixed point's
//! rounding (tested within stated bounds).
//!
//! Memory it adds: 132 bytes a particle (the ellipsoids and the keep balls, 64 bytes each,
//! and the cell order, 4) and 8 bytes a neighbour cell (counts and starts, at most 256³
//! cells), with the scan's scratch. These arrays are bound whole (not in windows): 64 bytes a
//! particle under a 128 MiB binding limit is 2M particles, past which the frame gets
//! [`GpuError::TooLarge`] naming the limit.

use super::buffers::{bind, compile, groups, small, whole, Grown};
use crate::error::GpuError;
use crate::pipelines::{dispatch, Pipelines};
use crate::scan::PrefixScan;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use sph_core::surface::{bulk_spread, NeighbourGrid, SurfaceParams};

/// The uniform block of the anisotropic passes (WGSL `AnisoParams` of
/// `shaders/shared/surface_aniso.wgsl`; a layout test holds them equal).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuAnisoParams {
    /// Lower corner of neighbour cell (0, 0, 0) \[m\].
    pub cell_origin: [f32; 3],
    /// 1 / the neighbour cells' edge \[1/m\].
    pub cell_inv: f32,
    /// Neighbour cells per axis.
    pub cell_dims: [u32; 3],
    /// Neighbour cells in all.
    pub num_cells: u32,
    /// R² \[m²\].
    pub radius2: f32,
    /// 1 / λ_b, the bulk's covariance \[1/m²\].
    pub inv_bulk: f32,
    /// λ ([`AnisotropyParams::smoothing`](sph_core::surface::AnisotropyParams::smoothing)).
    pub smoothing: f32,
    /// k_r.
    pub max_ratio: f32,
    /// k_n.
    pub isolated: f32,
    /// σ_max.
    pub max_stretch: f32,
    /// N_ε.
    pub min_neighbours: u32,
    /// γ · iso · plateau, raw field units (the keep step's floor).
    pub keep_floor: f32,
    /// k_n R \[m\], the keep step's ball.
    pub keep_radius: f32,
    /// 1 / (k_n R)² \[1/m²\].
    pub keep_inv2: f32,
    /// Padding to a multiple of 16 bytes.
    pub _pad: [u32; 2],
}

impl GpuAnisoParams {
    /// The block for particles of box `lo`..`hi` \[m\] and spacing `spacing` \[m\], with the
    /// numbers the CPU reference computes, in its order.
    pub fn new(params: &SurfaceParams, spacing: f32, lo: Vec3, hi: Vec3) -> Self {
        let a = &params.anisotropy;
        let radius = params.radius * spacing;
        let cells = NeighbourGrid::around(lo, hi, radius);
        let keep_radius = a.isolated * radius;
        Self {
            cell_origin: cells.origin.to_array(),
            cell_inv: cells.inv,
            cell_dims: cells.dims,
            num_cells: cells.len() as u32,
            radius2: radius * radius,
            inv_bulk: 1.0 / bulk_spread(spacing, radius),
            smoothing: a.smoothing,
            max_ratio: a.max_ratio,
            isolated: a.isolated,
            max_stretch: a.max_stretch,
            min_neighbours: a.min_neighbours,
            keep_floor: a.keep * params.raw_iso(),
            keep_radius,
            keep_inv2: 1.0 / (keep_radius * keep_radius),
            _pad: [0; 2],
        }
    }
}

/// The compiled anisotropic passes (the splat is the field stage's).
#[derive(Clone, Debug)]
pub(super) struct AnisoPipelines {
    count: wgpu::ComputePipeline,
    scatter: wgpu::ComputePipeline,
    sort: wgpu::ComputePipeline,
    ellipsoids: wgpu::ComputePipeline,
}

impl AnisoPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [count, scatter, sort] =
            compile(device, "surface_neighbours", ["count", "scatter", "sort"]);
        let [ellipsoids] = compile(device, "surface_ellipsoids", ["ellipsoids_of_particles"]);
        Self {
            count,
            scatter,
            sort,
            ellipsoids,
        }
    }
}

/// The anisotropic stage's buffers, grown on demand.
pub(super) struct Anisotropy {
    pub(super) uniform: wgpu::Buffer,
    counts: Grown,
    start: Grown,
    order: Grown,
    ellipsoids: Grown,
    keep: Grown,
    /// Particles and neighbour cells of the last run (`None` when the last mesh was
    /// isotropic).
    last: Option<(u32, u32)>,
}

/// What the field stage binds of this stage: the ellipsoids and the keep balls (one entry a
/// particle each, the latter cleared by the field stage), and their uniform block.
pub(super) struct Ellipsoids {
    pub(super) ellipsoids: wgpu::Buffer,
    pub(super) keep: wgpu::Buffer,
    pub(super) uniform: wgpu::Buffer,
    pub(super) count: u32,
}

/// Bytes of one ellipsoid.
const ELLIPSOID: u64 = std::mem::size_of::<sph_core::surface::Ellipsoid>() as u64;

impl Anisotropy {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        Self {
            uniform: small(
                device,
                "sph.surface.aniso_params",
                std::mem::size_of::<GpuAnisoParams>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            counts: Grown::storage("sph.surface.neighbour_counts"),
            start: Grown::storage("sph.surface.neighbour_start"),
            order: Grown::storage("sph.surface.neighbour_order"),
            ellipsoids: Grown::storage("sph.surface.ellipsoids"),
            keep: Grown::storage("sph.surface.keep"),
            last: None,
        }
    }

    /// Forgets the last run (an isotropic mesh follows).
    pub(super) fn reset(&mut self) {
        self.last = None;
    }

    /// Records into `enc` the sort of the `count` particles of `particles` into their
    /// neighbour cells and each one's ellipsoid (one compute pass; the caller submits: on
    /// its own to time the stage, or with the rest of the frame).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        enc: &mut wgpu::CommandEncoder,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
        p: &AnisoPipelines,
        scan: &Pipelines,
        surf: &wgpu::Buffer,
        particles: &wgpu::Buffer,
        count: u32,
        ap: &GpuAnisoParams,
    ) -> Result<Ellipsoids, GpuError> {
        self.last = None;
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(ap));
        // One more count than cells, zero, so that the scan's last entry is the total.
        let cell_bytes = 4 * (ap.num_cells as u64 + 1);
        let counts = self.counts.get_owned(device, cell_bytes)?;
        let start = self.start.get_owned(device, cell_bytes)?;
        let order = self.order.get_owned(device, 4 * count as u64)?;
        let ellipsoids = self
            .ellipsoids
            .get_owned(device, ELLIPSOID * count as u64)?;
        let keep = self.keep.get_owned(device, ELLIPSOID * count as u64)?;
        let prefix = PrefixScan::new(device, scan, &counts, &start, ap.num_cells + 1)?;
        let u = &self.uniform;
        let bind_cells = |pipeline, label| {
            bind(
                device,
                pipeline,
                label,
                &[
                    whole(0, surf),
                    whole(1, particles),
                    whole(2, &counts),
                    whole(3, &start),
                    whole(4, &order),
                    whole(7, u),
                ],
            )
        };
        let count_bg = bind(
            device,
            &p.count,
            "sph.surface.neighbour_count",
            &[
                whole(0, surf),
                whole(1, particles),
                whole(2, &counts),
                whole(7, u),
            ],
        );
        let scatter_bg = bind_cells(&p.scatter, "sph.surface.neighbour_scatter");
        let sort_bg = bind(
            device,
            &p.sort,
            "sph.surface.neighbour_sort",
            &[whole(3, &start), whole(4, &order), whole(7, u)],
        );
        let ellipsoids_bg = bind(
            device,
            &p.ellipsoids,
            "sph.surface.ellipsoids",
            &[
                whole(0, surf),
                whole(1, particles),
                whole(3, &start),
                whole(4, &order),
                whole(5, &ellipsoids),
                whole(7, u),
            ],
        );
        let particle_groups = groups(device, "ellipsoids", count as u64)?;
        let cell_groups = groups(device, "neighbour sort", ap.num_cells as u64)?;
        enc.clear_buffer(&counts, 0, Some(cell_bytes.next_multiple_of(4)));
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.anisotropy"),
                timestamp_writes: timestamps,
            });
            dispatch(&mut pass, &p.count, &count_bg, particle_groups);
            prefix.record(scan, &mut pass);
            dispatch(&mut pass, &p.scatter, &scatter_bg, particle_groups);
            dispatch(&mut pass, &p.sort, &sort_bg, cell_groups);
            dispatch(&mut pass, &p.ellipsoids, &ellipsoids_bg, particle_groups);
        }
        self.last = Some((count, ap.num_cells));
        Ok(Ellipsoids {
            ellipsoids,
            keep,
            uniform: self.uniform.clone(),
            count,
        })
    }

    /// The last run's buffers and sizes: (particles, cells), then the cell starts, the order,
    /// the ellipsoids and the keep balls.
    #[allow(clippy::type_complexity)]
    pub(super) fn last(&self) -> Option<((u32, u32), [&wgpu::Buffer; 4])> {
        let sizes = self.last?;
        Some((
            sizes,
            [
                self.start.current()?,
                self.order.current()?,
                self.ellipsoids.current()?,
                self.keep.current()?,
            ],
        ))
    }
}
