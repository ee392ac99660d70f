//! Stage 4, cells (`shaders/surface_cells.wgsl`; CPU twin [`sph_core::surface::cells`]):
//! every point of the active bricks counts the crossed edges it owns (+x, +y, +z) and its
//! cell's triangles, and keeps its case and crossed edges in `point_info` for emission. The
//! counts are summed per group of [`WORKGROUP`] points in workgroup memory and only the group
//! sums are scanned ([`PrefixScan`]), into each group's first vertex and first triangle;
//! `totals` writes the mesh's sizes into the status buffer, which comes back (16 bytes, with
//! the field's overflow word) to size the mesh. Per point the passes keep three words (field,
//! case and crossed edges, first vertex), and the long scans run over groups, 1/256 of the
//! points.

use super::buffers::{bind, compile, part, whole, Grown};
use super::windows::BoundWindow;
use crate::error::GpuError;
use crate::pipelines::{dispatch, Pipelines, WORKGROUP};
use crate::scan::PrefixScan;

/// The compiled cell passes.
#[derive(Clone, Debug)]
pub(super) struct CellPipelines {
    classify: wgpu::ComputePipeline,
    totals: wgpu::ComputePipeline,
}

impl CellPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [classify, totals] = compile(device, "surface_cells", ["classify", "totals"]);
        Self { classify, totals }
    }
}

/// The cell stage's buffers: per point its info; per group of points its counts and their
/// scans (one entry more than there are groups, a 0 count, whose offset is the total).
pub(super) struct Cells {
    point_info: Grown,
    group_vertices: Grown,
    group_triangles: Grown,
    group_vertex_base: Grown,
    group_triangle_base: Grown,
}

/// What the cell stage binds in one frame.
pub(super) struct CellPass {
    pub(super) point_info: wgpu::Buffer,
    pub(super) group_vertices: wgpu::Buffer,
    pub(super) group_triangles: wgpu::Buffer,
    pub(super) group_vertex_base: wgpu::Buffer,
    pub(super) group_triangle_base: wgpu::Buffer,
    /// Points of the active bricks.
    pub(super) points: u32,
    /// Bytes of each group array.
    pub(super) group_bytes: u64,
    vertex_scan: PrefixScan,
    triangle_scan: PrefixScan,
    classify: Vec<(wgpu::BindGroup, [u32; 3])>,
    totals: wgpu::BindGroup,
}

/// The inputs of the cell stage from the earlier ones.
pub(super) struct CellInputs<'a> {
    pub(super) uniform: &'a wgpu::Buffer,
    pub(super) brick_map: &'a wgpu::Buffer,
    pub(super) active: &'a wgpu::Buffer,
    pub(super) tables: &'a wgpu::Buffer,
    pub(super) field: &'a wgpu::Buffer,
    pub(super) status: &'a wgpu::Buffer,
}

/// Groups of [`WORKGROUP`] points among `points`, with the extra entry.
pub(super) fn group_entries(points: u32) -> u32 {
    points.div_ceil(WORKGROUP) + 1
}

impl Cells {
    pub(super) fn new() -> Self {
        Self {
            point_info: Grown::windowed("sph.surface.point_info"),
            group_vertices: Grown::storage("sph.surface.group_vertices"),
            group_triangles: Grown::storage("sph.surface.group_triangles"),
            group_vertex_base: Grown::storage("sph.surface.group_vertex_base"),
            group_triangle_base: Grown::storage("sph.surface.group_triangle_base"),
        }
    }

    /// The buffers for `points` points bound in `windows`, and the bind groups of the passes.
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        p: &CellPipelines,
        scan: &Pipelines,
        windows: &[BoundWindow],
        points: u32,
        input: &CellInputs<'_>,
    ) -> Result<CellPass, GpuError> {
        let point_info = self.point_info.get_owned(device, 4 * points as u64)?;
        let groups = group_entries(points);
        let group_bytes = 4 * groups as u64;
        let gverts = self.group_vertices.get_owned(device, group_bytes)?;
        let gtris = self.group_triangles.get_owned(device, group_bytes)?;
        let gvbase = self.group_vertex_base.get_owned(device, group_bytes)?;
        let gtbase = self.group_triangle_base.get_owned(device, group_bytes)?;
        let vertex_scan = PrefixScan::new(device, scan, &gverts, &gvbase, groups)?;
        let triangle_scan = PrefixScan::new(device, scan, &gtris, &gtbase, groups)?;
        let classify = windows
            .iter()
            .map(|w| {
                let bg = bind(
                    device,
                    &p.classify,
                    "sph.surface.classify",
                    &[
                        whole(0, &w.uniform),
                        whole(1, input.brick_map),
                        whole(2, input.active),
                        whole(4, input.tables),
                        whole(5, &gverts),
                        whole(6, &gtris),
                        part(3, input.field, w.range),
                        part(10, &point_info, w.range),
                    ],
                );
                (bg, w.groups)
            })
            .collect();
        let totals = bind(
            device,
            &p.totals,
            "sph.surface.totals",
            &[
                whole(0, input.uniform),
                whole(7, &gvbase),
                whole(8, &gtbase),
                whole(9, input.status),
            ],
        );
        Ok(CellPass {
            point_info,
            group_vertices: gverts,
            group_triangles: gtris,
            group_vertex_base: gvbase,
            group_triangle_base: gtbase,
            points,
            group_bytes,
            vertex_scan,
            triangle_scan,
            classify,
            totals,
        })
    }

    /// The buffers of the last run: point info, group vertices, group triangles, and their
    /// scans; `None` before one.
    pub(super) fn last(&self) -> Option<[&wgpu::Buffer; 5]> {
        Some([
            self.point_info.current()?,
            self.group_vertices.current()?,
            self.group_triangles.current()?,
            self.group_vertex_base.current()?,
            self.group_triangle_base.current()?,
        ])
    }
}

impl CellPass {
    /// Zeroes the extra last count of each group array (classification writes the others).
    pub(super) fn clear(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.group_vertices, self.group_bytes - 4, Some(4));
        enc.clear_buffer(&self.group_triangles, self.group_bytes - 4, Some(4));
    }

    pub(super) fn record(
        &self,
        p: &CellPipelines,
        scan: &Pipelines,
        pass: &mut wgpu::ComputePass<'_>,
    ) {
        for (bg, groups) in &self.classify {
            dispatch(pass, &p.classify, bg, *groups);
        }
        self.scans_and_totals(p, scan, pass);
    }

    /// As [`Self::record`] for the one window of the one-submission path, its workgroups
    /// read from `indirect` at `offset` (written by `frame_args`, see [`super::args`]); the
    /// scans run over the capacity's groups (those past the active ones are cleared, see
    /// [`Self::clear_all`]).
    pub(super) fn record_indirect(
        &self,
        p: &CellPipelines,
        scan: &Pipelines,
        pass: &mut wgpu::ComputePass<'_>,
        indirect: &wgpu::Buffer,
        offset: u64,
    ) {
        let (bg, _) = &self.classify[0];
        pass.set_pipeline(&p.classify);
        pass.set_bind_group(0, bg, &[]);
        pass.dispatch_workgroups_indirect(indirect, offset);
        self.scans_and_totals(p, scan, pass);
    }

    fn scans_and_totals(
        &self,
        p: &CellPipelines,
        scan: &Pipelines,
        pass: &mut wgpu::ComputePass<'_>,
    ) {
        self.vertex_scan.record(scan, pass);
        self.triangle_scan.record(scan, pass);
        dispatch(pass, &p.totals, &self.totals, [1, 1, 1]);
    }

    /// Zeroes every count of both group arrays: on the one-submission path classification
    /// writes only the active groups' counts and the scans run over all.
    pub(super) fn clear_all(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.group_vertices, 0, Some(self.group_bytes));
        enc.clear_buffer(&self.group_triangles, 0, Some(self.group_bytes));
    }
}
