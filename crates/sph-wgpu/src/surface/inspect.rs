//! The stages' buffers read back after a reconstruction, laid out as the CPU twins of
//! `sph_core::surface` take and return them, so that a test holds the GPU mesher to its twins
//! stage by stage (or feeds one stage's GPU output to the next stage's twin).

use super::cells::group_entries;
use super::{GpuSurface, BRICK_POINTS};
use crate::error::GpuError;
use crate::readback::read_buffer;
use sph_core::surface::bounds::BoundsWords;
use sph_core::surface::Ellipsoid;

/// What each stage of the last reconstruction left in its buffers.
#[derive(Clone, Debug, PartialEq)]
pub struct StageBuffers {
    /// Stage 1: the bounds words (`sph_core::surface::bounds::bounds_words`); `None` when
    /// the positions came from the CPU.
    pub bounds: Option<BoundsWords>,
    /// The anisotropic kernel's stage (all four empty after an isotropic mesh): each
    /// neighbour cell's first entry in `cell_order`, and one past the last
    /// (`NeighbourCells::start`).
    pub cell_start: Vec<u32>,
    /// The particles cell by cell (`NeighbourCells::order`).
    pub cell_order: Vec<u32>,
    /// Each particle's ellipsoid (`ellipsoids`).
    pub ellipsoids: Vec<Ellipsoid>,
    /// Each particle's keep ball, amplitude 0 for none (`brick_keep`).
    pub keep: Vec<Ellipsoid>,
    /// Stage 2: the brick of each slot, and the slot of each brick (`ActiveBricks`).
    pub active: Vec<u32>,
    /// The slot of each brick (or `NONE`).
    pub brick_map: Vec<u32>,
    /// Stage 3: the fixed-point field per point of the active bricks (`brick_field`).
    pub field: Vec<u32>,
    /// Stage 4: each point's case and crossed edges, and the counts per group of points
    /// with the extra last entry (`cells::classify`), and their exclusive scans.
    pub point_info: Vec<u32>,
    /// Vertices per group of points.
    pub group_vertices: Vec<u32>,
    /// Triangles per group of points.
    pub group_triangles: Vec<u32>,
    /// The exclusive scan of `group_vertices`.
    pub group_vertex_base: Vec<u32>,
    /// The exclusive scan of `group_triangles`.
    pub group_triangle_base: Vec<u32>,
    /// Stage 5: each point's first vertex; written only for points with a crossed edge, and
    /// only when there was a mesh to emit (elsewhere it holds what an earlier frame left).
    pub vertex_base: Vec<u32>,
}

impl GpuSurface {
    /// The buffers of every stage of the last reconstruction, read back (`None` before a
    /// reconstruction has reached the cell stage). The arrays of stages the last one did not
    /// reach hold what an earlier one left. For tests and debugging: each buffer is one more
    /// submission and wait.
    pub fn read_stages(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Option<StageBuffers>, GpuError> {
        let Some(stats) = self.last else {
            return Ok(None);
        };
        let (Some((active, brick_map)), Some(cells)) = (self.bricks.last(), self.cells.last())
        else {
            return Ok(None);
        };
        let read = |buffer: Option<&wgpu::Buffer>, n: usize, what| match buffer {
            Some(b) if n > 0 => read_buffer::<u32>(device, queue, b, 0, n, what),
            _ => Ok(Vec::new()),
        };
        let slots = stats.active_bricks as usize;
        let points = slots * BRICK_POINTS as usize;
        let groups = if slots == 0 {
            0
        } else {
            group_entries(points as u32) as usize
        };
        let bounds = match self.bounds.last() {
            Some(b) => Some(
                read(Some(b), 8, "surface bounds")?
                    .try_into()
                    .expect("8 words read"),
            ),
            None => None,
        };
        let [info, gverts, gtris, gvbase, gtbase] = cells.map(Some);
        let (mut cell_start, mut cell_order, mut ellipsoids, mut keep) = Default::default();
        if let Some(((n, num_cells), [start, order, e, k])) = self.aniso.last() {
            let n = n as usize;
            cell_start = read(Some(start), num_cells as usize + 1, "surface cell start")?;
            cell_order = read(Some(order), n, "surface cell order")?;
            ellipsoids = read_buffer(device, queue, e, 0, n, "surface ellipsoids")?;
            keep = read_buffer(device, queue, k, 0, n, "surface keep")?;
        }
        Ok(Some(StageBuffers {
            bounds,
            cell_start,
            cell_order,
            ellipsoids,
            keep,
            active: read(Some(active), slots, "surface active list")?,
            brick_map: read(Some(brick_map), stats.bricks as usize, "surface brick map")?,
            field: read(self.field.last(), points, "surface field")?,
            point_info: read(info, points, "surface point info")?,
            group_vertices: read(gverts, groups, "surface group vertices")?,
            group_triangles: read(gtris, groups, "surface group triangles")?,
            group_vertex_base: read(gvbase, groups, "surface group vertex base")?,
            group_triangle_base: read(gtbase, groups, "surface group triangle base")?,
            vertex_base: read(self.emit.last_vertex_base(), points, "surface vertex base")?,
        }))
    }
}
