//! Stage 5, emission (`shaders/surface_emit.wgsl`; its CPU twin is
//! [`sph_core::surface::marching_cubes`], which orders the same vertices and triangles by
//! point index): each group scans its points' counts again in workgroup memory from the
//! group's first vertex or triangle; `vertices` writes each crossed edge's vertex with its
//! normal, `triangles` finds each corner by its edge (lower point, axis) through the points'
//! first vertices, so shared edges share their vertex (welded). Every mesh window's vertices
//! precede every triangle (a corner on a neighbour's edge reads its first vertex). The mesh
//! stays in this stage's buffers ([`super::GpuMesh`]) or is read back into a
//! [`sph_core::surface::Mesh`].

use super::buffers::{bind, compile, part, whole, Grown};
use super::windows::BoundMeshWindow;
use crate::error::GpuError;
use crate::pipelines::dispatch;

/// The compiled emission passes.
#[derive(Clone, Debug)]
pub(super) struct EmitPipelines {
    vertices: wgpu::ComputePipeline,
    triangles: wgpu::ComputePipeline,
}

impl EmitPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [vertices, triangles] = compile(device, "surface_emit", ["vertices", "triangles"]);
        Self {
            vertices,
            triangles,
        }
    }
}

/// Emission's buffers: each point's first vertex, and the mesh (three f32 a vertex in
/// `positions` and `normals`, three u32 a triangle in `indices`).
pub(super) struct Emit {
    vertex_base: Grown,
    positions: Grown,
    normals: Grown,
    indices: Grown,
}

/// The mesh's buffers of one frame.
pub(super) struct MeshBuffers {
    pub(super) positions: wgpu::Buffer,
    pub(super) normals: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
}

/// What emission reads from the earlier stages.
pub(super) struct EmitInputs<'a> {
    pub(super) brick_map: &'a wgpu::Buffer,
    pub(super) active: &'a wgpu::Buffer,
    pub(super) tables: &'a wgpu::Buffer,
    pub(super) field: &'a wgpu::Buffer,
    pub(super) point_info: &'a wgpu::Buffer,
    pub(super) group_vertex_base: &'a wgpu::Buffer,
    pub(super) group_triangle_base: &'a wgpu::Buffer,
}

impl Emit {
    pub(super) fn new() -> Self {
        Self {
            vertex_base: Grown::windowed("sph.surface.vertex_base"),
            positions: Grown::windowed("sph.surface.positions"),
            normals: Grown::windowed("sph.surface.normals"),
            indices: Grown::windowed("sph.surface.indices"),
        }
    }

    /// The mesh's buffers for `vertices` and `triangles`.
    pub(super) fn mesh_buffers(
        &mut self,
        device: &wgpu::Device,
        vertices: u32,
        triangles: u32,
    ) -> Result<MeshBuffers, GpuError> {
        let (vbytes, tbytes) = (12 * vertices as u64, 12 * triangles as u64);
        Ok(MeshBuffers {
            positions: self.positions.get_owned(device, vbytes)?,
            normals: self.normals.get_owned(device, vbytes)?,
            indices: self.indices.get_owned(device, tbytes)?,
        })
    }

    /// The mesh's buffers as last written (`None` before a mesh).
    pub(super) fn last_mesh(&self) -> Option<(&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer)> {
        Some((
            self.positions.current()?,
            self.normals.current()?,
            self.indices.current()?,
        ))
    }

    /// Each point's first vertex as last written (`None` before a mesh).
    pub(super) fn last_vertex_base(&self) -> Option<&wgpu::Buffer> {
        self.vertex_base.current()
    }

    /// Records emission over `windows` into `enc`, one compute pass: every window's vertices,
    /// then every window's triangles. With `indirect` (the one window of the one-submission
    /// path) both read their workgroups from that buffer and offset (written by `mesh_args`,
    /// see [`super::args`]) instead of the windows'.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record(
        &mut self,
        device: &wgpu::Device,
        p: &EmitPipelines,
        enc: &mut wgpu::CommandEncoder,
        windows: &[BoundMeshWindow],
        point_bytes: u64,
        input: &EmitInputs<'_>,
        mesh: &MeshBuffers,
        indirect: Option<(&wgpu::Buffer, u64)>,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) -> Result<(), GpuError> {
        let vbase = self.vertex_base.get_owned(device, point_bytes)?;
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for w in windows {
            if let Some(out) = w.vertices {
                let bg = bind(
                    device,
                    &p.vertices,
                    "sph.surface.vertices",
                    &[
                        whole(0, &w.uniform),
                        whole(1, input.brick_map),
                        whole(2, input.active),
                        whole(6, input.group_vertex_base),
                        part(3, input.field, w.range),
                        part(5, &vbase, w.range),
                        part(10, input.point_info, w.range),
                        part(7, &mesh.positions, out),
                        part(8, &mesh.normals, out),
                    ],
                );
                vertices.push((bg, w.groups));
            }
            if let Some(out) = w.triangles {
                let bg = bind(
                    device,
                    &p.triangles,
                    "sph.surface.triangles",
                    &[
                        whole(0, &w.uniform),
                        whole(1, input.brick_map),
                        whole(2, input.active),
                        whole(4, input.tables),
                        whole(11, input.group_triangle_base),
                        part(5, &vbase, w.range),
                        part(10, input.point_info, w.range),
                        part(9, &mesh.indices, out),
                    ],
                );
                triangles.push((bg, w.groups));
            }
        }
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sph.surface.emit"),
            timestamp_writes: timestamps,
        });
        let mut run = |pipeline, bg, groups: [u32; 3]| match indirect {
            None => dispatch(&mut pass, pipeline, bg, groups),
            Some((buffer, offset)) => {
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, bg, &[]);
                pass.dispatch_workgroups_indirect(buffer, offset);
            }
        };
        for (bg, groups) in &vertices {
            run(&p.vertices, bg, *groups);
        }
        for (bg, groups) in &triangles {
            run(&p.triangles, bg, *groups);
        }
        Ok(())
    }
}
