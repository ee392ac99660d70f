//! The one-submission path of [`GpuSurface::mesh`]: when the last frame's sizes with a
//! quarter of headroom ([`Capacities`]) fit one window, the anisotropic kernel's stage, the
//! active bricks, the field and cells and emission are recorded into one command buffer,
//! sized on the GPU ([`super::args`]), and one small status block comes back at the end:
//! the totals, the active count and the overflow words, with the mesh itself in the same
//! copy when it is read back. The dispatches are the staged path's, in the same order, over
//! the same slots, so the mesh is the same bit for bit (tested against the staged and the
//! windowed path). A frame that passes a capacity comes back as such (`Ok(None)`), and is
//! meshed again on the staged path.

use super::args::{point_groups, Capacities, FastWords, GpuFastCaps, EMIT_ARGS, POINT_ARGS};
use super::cells::CellInputs;
use super::emit::EmitInputs;
use super::field::Splat;
use super::windows::{BoundMeshWindow, BoundWindow};
use super::{GpuAnisoParams, GpuSurface, GpuSurfaceError, GpuSurfaceParams, BRICK_POINTS};
use crate::pipelines::dispatch;
use sph_core::surface::Mesh;

/// The frame's counts as they came back.
pub(super) struct FastResult {
    pub(super) words: FastWords,
    /// Vertices, triangles, the field's overflow word.
    pub(super) totals: [u32; 3],
    /// The mesh, when it was read back and nothing overflowed.
    pub(super) mesh: Option<Mesh>,
    /// GPU time of each pass \[ms\] (see [`super::SurfaceStats::gpu_stage_ms`]).
    pub(super) gpu_ms: Option<[f64; 4]>,
}

/// Timestamps at the start and end of each pass of the one submission (ellipsoids, bricks,
/// field and cells, emission), resolved into a buffer that is read back with the status
/// block: the stages' GPU times at no extra read-back.
pub(super) struct PassTimes {
    set: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    period_ns: f32,
}

/// The timed passes.
const TIMED: u32 = 4;

impl PassTimes {
    /// `None` on a device without `TIMESTAMP_QUERY`.
    pub(super) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        Some(Self {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("sph.surface.pass_times"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * TIMED,
            }),
            resolved: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.surface.pass_times"),
                size: 16 * TIMED as u64,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period(),
        })
    }

    fn writes(&self, pass: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * pass),
            end_of_pass_write_index: Some(2 * pass + 1),
        }
    }

    /// Resolves the timestamps of passes `first..` (those that were written) to the start of
    /// the buffer (a resolve's offset must be a multiple of 256).
    fn resolve(&self, enc: &mut wgpu::CommandEncoder, first: u32) {
        enc.resolve_query_set(&self.set, 2 * first..2 * TIMED, &self.resolved, 0);
    }

    /// Each pass's milliseconds from the resolved ticks (passes before `first` get 0).
    fn ms(&self, bytes: &[u8], first: u32) -> [f64; 4] {
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(bytes);
        std::array::from_fn(|k| {
            let Some(j) = (k as u32).checked_sub(first) else {
                return 0.0;
            };
            let j = 2 * j as usize;
            let dt = ticks[j + 1].saturating_sub(ticks[j]);
            dt as f64 * self.period_ns as f64 * 1e-6
        })
    }
}

impl GpuSurface {
    /// The capacities this frame may run in one submission with: the last frame's, with the
    /// slots clamped to the grid's bricks, when the per-point arrays and the mesh's fit one
    /// binding; `None` otherwise (or before a first frame, or when turned off).
    pub(super) fn fast_capacities(
        &self,
        device: &wgpu::Device,
        gp: &GpuSurfaceParams,
    ) -> Option<Capacities> {
        let caps = self.capacities.filter(|_| self.one_submission)?;
        let slots = caps.slots.min(gp.num_bricks);
        let limit = self.binding_limit(device);
        let max_dim = device.limits().max_compute_workgroups_per_dimension;
        let fits = 4 * slots as u64 * BRICK_POINTS as u64 <= limit
            && 12 * caps.vertices.max(caps.triangles) as u64 <= limit
            && point_groups(slots, max_dim).is_some();
        fits.then_some(Capacities { slots, ..caps })
    }

    /// Stages 1a–5 in one submission within `caps`, and the one read-back of the status
    /// block (and of the mesh, if `read_back`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn one_submission(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        particles: &wgpu::Buffer,
        count: u32,
        gp: &GpuSurfaceParams,
        aniso: Option<&GpuAnisoParams>,
        caps: Capacities,
        groups: ([u32; 3], [u32; 3]),
        read_back: bool,
    ) -> Result<FastResult, GpuSurfaceError> {
        let (particle_groups, splat_groups) = groups;
        let p = self.pipelines.clone();
        let c = &self.common;
        let (uniform, status, tables) = (c.uniform.clone(), c.status.clone(), c.tables.clone());
        let mut enc = device.create_command_encoder(&Default::default());
        if self.pass_times.is_none() {
            self.pass_times = Some(PassTimes::new(device, queue));
        }
        let times = self.pass_times.as_ref().and_then(Option::as_ref);
        let timed = |pass| times.map(|t| t.writes(pass));
        // 1a. The anisotropic kernel's ellipsoids.
        let ellipsoids = match aniso {
            None => None,
            Some(ap) => Some(self.aniso.record(
                device,
                queue,
                &mut enc,
                timed(0),
                &p.aniso,
                &p.scan,
                &uniform,
                particles,
                count,
                ap,
            )?),
        };
        let splat = match &ellipsoids {
            None => Splat::Spheres(particles),
            Some(e) => Splat::Ellipsoids(e),
        };
        // 2. Active bricks, then their count against the capacity: the frame's parameters
        // with it go into the uniform block every later pass reads.
        let (active, brick_map) = self.bricks.record(
            device,
            &mut enc,
            timed(1),
            &p.bricks,
            &p.scan,
            &uniform,
            particles,
            particle_groups,
            gp.num_bricks,
        )?;
        let max_groups = device.limits().max_compute_workgroups_per_dimension;
        self.args.write_caps(
            queue,
            &GpuFastCaps {
                slots: caps.slots,
                vertices: caps.vertices,
                triangles: caps.triangles,
                max_groups,
            },
        );
        let [frame_bg, mesh_bg] =
            self.args
                .bind(device, &p.args, &uniform, self.bricks.count(), &status);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.frame_args"),
                timestamp_writes: None,
            });
            dispatch(&mut pass, &p.args.frame, &frame_bg, [1, 1, 1]);
        }
        let params_bytes = std::mem::size_of::<GpuSurfaceParams>() as u64;
        enc.copy_buffer_to_buffer(&self.args.params, 0, &uniform, 0, params_bytes);

        // 3–4. Field and cells over the capacity's slots, one window, classification sized
        // by `frame_args`; then emission's size from the totals.
        let points = caps.slots * BRICK_POINTS;
        let point_bytes = 4 * points as u64;
        let window = BoundWindow {
            uniform: uniform.clone(),
            range: (0, point_bytes),
            groups: [0; 3],
        };
        let field = self.field.prepare(
            device,
            &p.field,
            std::slice::from_ref(&window),
            point_bytes,
            splat,
            &brick_map,
            &status,
            splat_groups,
        )?;
        let cells = self.cells.prepare(
            device,
            &p.cells,
            &p.scan,
            std::slice::from_ref(&window),
            points,
            &CellInputs {
                uniform: &uniform,
                brick_map: &brick_map,
                active: &active,
                tables: &tables,
                field: &field.values,
                status: &status,
            },
        )?;
        field.clear(&mut enc);
        cells.clear_all(&mut enc);
        enc.clear_buffer(&status, 0, None);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.field"),
                timestamp_writes: timed(2),
            });
            field.record(&p.field, &mut pass);
            cells.record_indirect(
                &p.cells,
                &p.scan,
                &mut pass,
                &self.args.indirect,
                POINT_ARGS,
            );
            dispatch(&mut pass, &p.args.mesh, &mesh_bg, [1, 1, 1]);
        }

        // 5. Emission into the mesh's buffers of the capacity, sized by `mesh_args`.
        let mesh = self
            .emit
            .mesh_buffers(device, caps.vertices, caps.triangles)?;
        let (vbytes, tbytes) = (12 * caps.vertices as u64, 12 * caps.triangles as u64);
        let mesh_window = BoundMeshWindow {
            uniform: uniform.clone(),
            range: (0, point_bytes),
            vertices: Some((0, vbytes)),
            triangles: Some((0, tbytes)),
            groups: [0; 3],
        };
        self.emit.record(
            device,
            &p.emit,
            &mut enc,
            std::slice::from_ref(&mesh_window),
            point_bytes,
            &EmitInputs {
                brick_map: &brick_map,
                active: &active,
                tables: &tables,
                field: &field.values,
                point_info: &cells.point_info,
                group_vertex_base: &cells.group_vertex_base,
                group_triangle_base: &cells.group_triangle_base,
            },
            &mesh,
            Some((&self.args.indirect, EMIT_ARGS)),
            timed(3),
        )?;
        // The ellipsoids' pass ran only for the anisotropic kernel.
        let first_timed = if aniso.is_some() { 0 } else { 1 };
        if let Some(t) = times {
            t.resolve(&mut enc, first_timed);
        }

        // The one read-back: the status block, and the capacity's mesh (only the counted
        // part is kept) when the mesh leaves the GPU.
        let mut parts = vec![(&status, 16), (&self.args.fast, 16)];
        if let Some(t) = times {
            parts.push((&t.resolved, 16 * TIMED as u64));
        }
        let mesh_at = parts.len();
        if read_back {
            parts.extend([
                (&mesh.positions, vbytes),
                (&mesh.normals, vbytes),
                (&mesh.indices, tbytes),
            ]);
        }
        let result = self.common.staging.read_with(
            device,
            queue,
            enc,
            &parts,
            "surface status and mesh",
            |bytes| {
                let status: Vec<u32> = bytemuck::pod_collect_to_vec(bytes[0]);
                let words = FastWords::of(&bytemuck::pod_collect_to_vec::<u8, u32>(bytes[1]));
                let (nv, nt) = (status[0] as usize, status[1] as usize);
                let fits = !words.slot_overflow && !words.mesh_overflow;
                let mesh = (read_back && fits).then(|| Mesh {
                    positions: bytemuck::pod_collect_to_vec(&bytes[mesh_at][..12 * nv]),
                    normals: bytemuck::pod_collect_to_vec(&bytes[mesh_at + 1][..12 * nv]),
                    indices: bytemuck::pod_collect_to_vec(&bytes[mesh_at + 2][..12 * nt]),
                });
                FastResult {
                    words,
                    totals: [status[0], status[1], status[2]],
                    mesh,
                    gpu_ms: times.map(|t| t.ms(bytes[2], first_timed)),
                }
            },
        )?;
        Ok(result)
    }
}
