//! The one-submission path's sizing on the GPU (`shaders/surface_args.wgsl`; its CPU twin is
//! [`point_groups`] here, the same split as the staged path's `buffers::groups`).
//!
//! On the staged path every stage ends in a submission whose few words come back to size
//! the next. On this path the per-point buffers and the mesh's are sized from capacities
//! (`Capacities`) kept across frames (a quarter more than the last frame needed), and two
//! single-invocation passes size the rest on the GPU: `frame_args`, after the active bricks,
//! writes the frame's parameters with the active count (copied into the uniform block the
//! later passes read) and the per-point passes' indirect workgroups; `mesh_args`, after the
//! totals, emission's. Past a capacity they write no workgroups and set an overflow word
//! instead, so nothing is written out of bounds; the CPU reads the words back with the
//! totals (one read-back at the end) and, on an overflow, meshes the frame again on the
//! staged path, which sizes everything exactly, and grows the capacities from it.

use super::buffers::{bind, compile, small, whole, STORAGE};
use super::params::GpuSurfaceParams;
use super::BRICK_POINTS;
use crate::pipelines::{split_groups, WORKGROUP};
use bytemuck::{Pod, Zeroable};

/// The capacities the one-submission path sizes its buffers to (WGSL `FastCaps`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuFastCaps {
    /// Active-brick slots the per-point buffers hold.
    pub slots: u32,
    /// Vertices the mesh's buffers hold.
    pub vertices: u32,
    /// Triangles the mesh's buffers hold.
    pub triangles: u32,
    /// `max_compute_workgroups_per_dimension`: indirect grids past it are split over y.
    pub max_groups: u32,
}

/// What the last frame needed, with headroom: the sizes the next frame's one submission is
/// planned with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Capacities {
    pub(super) slots: u32,
    pub(super) vertices: u32,
    pub(super) triangles: u32,
}

impl Capacities {
    /// A quarter more than `slots` active bricks, `vertices` and `triangles` (and a floor,
    /// so that a nearly empty frame does not make the next one overflow).
    pub(super) fn after(slots: u32, vertices: u32, triangles: u32) -> Self {
        let grow = |n: u32, floor: u32| n.saturating_add(n / 4).max(floor);
        Self {
            slots: grow(slots, 8),
            vertices: grow(vertices, 1024),
            triangles: grow(triangles, 2048),
        }
    }
}

/// The workgroups of [`WORKGROUP`] points over `slots` active bricks, as `frame_args` and
/// `mesh_args` write them (`None` past the per-dimension limit squared).
pub fn point_groups(slots: u32, max_per_dim: u32) -> Option<[u32; 3]> {
    let groups = slots.checked_mul(BRICK_POINTS / WORKGROUP)?;
    split_groups(groups, max_per_dim)
}

/// The compiled sizing passes.
#[derive(Clone, Debug)]
pub(super) struct ArgsPipelines {
    pub(super) frame: wgpu::ComputePipeline,
    pub(super) mesh: wgpu::ComputePipeline,
}

impl ArgsPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [frame, mesh] = compile(device, "surface_args", ["frame_args", "mesh_args"]);
        Self { frame, mesh }
    }
}

/// The sizing passes' buffers: the capacities, the frame's parameters as `frame_args`
/// writes them, the indirect arguments (per-point passes at 0, emission at 16 bytes) and
/// the words that come back (active bricks, slot overflow, mesh overflow, unused).
pub(super) struct Args {
    caps: wgpu::Buffer,
    pub(super) params: wgpu::Buffer,
    pub(super) indirect: wgpu::Buffer,
    pub(super) fast: wgpu::Buffer,
}

/// Byte offsets of the two indirect dispatches in [`Args::indirect`].
pub(super) const POINT_ARGS: u64 = 0;
pub(super) const EMIT_ARGS: u64 = 16;

/// The words `frame_args` and `mesh_args` leave in [`Args::fast`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct FastWords {
    /// Active bricks (whether they fit or not).
    pub(super) num_active: u32,
    /// The active bricks passed the slot capacity (nothing was meshed).
    pub(super) slot_overflow: bool,
    /// The mesh passed its capacity (nothing was emitted).
    pub(super) mesh_overflow: bool,
}

impl FastWords {
    pub(super) fn of(words: &[u32]) -> Self {
        Self {
            num_active: words[0],
            slot_overflow: words[1] != 0,
            mesh_overflow: words[2] != 0,
        }
    }
}

impl Args {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let params_bytes = std::mem::size_of::<GpuSurfaceParams>() as u64;
        Self {
            caps: small(device, "sph.surface.fast_caps", 16, STORAGE),
            params: small(device, "sph.surface.frame_params", params_bytes, STORAGE),
            indirect: small(
                device,
                "sph.surface.indirect",
                32,
                STORAGE | wgpu::BufferUsages::INDIRECT,
            ),
            fast: small(device, "sph.surface.fast", 16, STORAGE),
        }
    }

    /// Writes the capacities of this frame.
    pub(super) fn write_caps(&self, queue: &wgpu::Queue, caps: &GpuFastCaps) {
        queue.write_buffer(&self.caps, 0, bytemuck::bytes_of(caps));
    }

    /// The bind groups of `frame_args` (with the active count of the brick stage) and
    /// `mesh_args` (with the cell stage's totals in `status`).
    pub(super) fn bind(
        &self,
        device: &wgpu::Device,
        p: &ArgsPipelines,
        uniform: &wgpu::Buffer,
        num_active: &wgpu::Buffer,
        status: &wgpu::Buffer,
    ) -> [wgpu::BindGroup; 2] {
        let frame = bind(
            device,
            &p.frame,
            "sph.surface.frame_args",
            &[
                whole(0, uniform),
                whole(1, num_active),
                whole(2, &self.caps),
                whole(3, &self.params),
                whole(4, &self.indirect),
                whole(5, &self.fast),
            ],
        );
        let mesh = bind(
            device,
            &p.mesh,
            "sph.surface.mesh_args",
            &[
                whole(0, uniform),
                whole(2, &self.caps),
                whole(4, &self.indirect),
                whole(5, &self.fast),
                whole(6, status),
            ],
        );
        [frame, mesh]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Past 65535 workgroups the grid goes 2-D, covering every point with less than one
    /// row to spare; an empty list gets no workgroup.
    #[test]
    fn point_groups_split_past_the_limit() {
        assert_eq!(point_groups(0, 65535), Some([0, 0, 0]));
        assert_eq!(point_groups(3, 65535), Some([6, 1, 1]));
        let [x, y, z] = point_groups(100_000, 65535).unwrap();
        assert_eq!((x, z), (65535, 1));
        assert!(x as u64 * y as u64 >= 200_000 && (x as u64 * (y as u64 - 1)) < 200_000);
        assert_eq!(point_groups(u32::MAX, 65535), None);
    }

    #[test]
    fn capacities_leave_a_quarter_of_headroom() {
        let c = Capacities::after(400, 100_000, 200_000);
        assert_eq!((c.slots, c.vertices, c.triangles), (500, 125_000, 250_000));
        assert_eq!(Capacities::after(0, 0, 0).slots, 8);
    }
}
