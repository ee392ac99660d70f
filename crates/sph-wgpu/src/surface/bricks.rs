//! Stage 2, active bricks (`shaders/surface_bricks.wgsl`; CPU twin
//! [`sph_core::surface::ActiveBricks::of`]): the grid is cut into bricks of [`BRICK`]³ cells;
//! each particle flags (`mark`) the bricks with a cell within its reach, the flags are
//! scanned ([`PrefixScan`]) and compacted (`compact`) into a list of active bricks in index
//! order, each given a slot, and a map from brick to slot. Only these bricks get memory and
//! threads, so the work follows the fluid, not its bounding box. Their count comes back
//! (4 bytes) to size the per-point buffers.

use super::buffers::{bind, compile, groups, small, whole, Grown, Staging, STORAGE};
use crate::error::GpuError;
use crate::pipelines::{dispatch, Pipelines};
use crate::scan::PrefixScan;
pub use sph_core::surface::bricks::{BRICK, BRICK_POINTS};

/// The compiled brick passes.
#[derive(Clone, Debug)]
pub(super) struct BrickPipelines {
    mark: wgpu::ComputePipeline,
    compact: wgpu::ComputePipeline,
}

impl BrickPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [mark, compact] = compile(device, "surface_bricks", ["mark", "compact"]);
        Self { mark, compact }
    }
}

/// The buffers of the brick stage: per brick a flag, its scanned offset, its slot
/// (`brick_map`); per slot its brick (`active`); and the number of active bricks.
pub(super) struct Bricks {
    flags: Grown,
    offsets: Grown,
    active: Grown,
    brick_map: Grown,
    num_active: wgpu::Buffer,
}

/// The outputs the later stages bind.
pub(super) struct ActiveList {
    pub(super) active: wgpu::Buffer,
    pub(super) brick_map: wgpu::Buffer,
    pub(super) num_active: u32,
}

impl Bricks {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        Self {
            flags: Grown::storage("sph.surface.brick_flags"),
            offsets: Grown::storage("sph.surface.brick_offsets"),
            active: Grown::storage("sph.surface.active_bricks"),
            brick_map: Grown::storage("sph.surface.brick_map"),
            num_active: small(device, "sph.surface.num_active", 16, STORAGE),
        }
    }

    /// Flags, scans and compacts the bricks of `num_bricks` reached by the particles (one
    /// submission), and reads their count back.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        p: &BrickPipelines,
        scan: &Pipelines,
        uniform: &wgpu::Buffer,
        staging: &mut Staging,
        particles: &wgpu::Buffer,
        particle_groups: [u32; 3],
        num_bricks: u32,
    ) -> Result<ActiveList, GpuError> {
        let mut enc = device.create_command_encoder(&Default::default());
        let (active, brick_map) = self.record(
            device,
            &mut enc,
            None,
            p,
            scan,
            uniform,
            particles,
            particle_groups,
            num_bricks,
        )?;
        let w = staging.read(
            device,
            queue,
            enc,
            &[(&self.num_active, 4)],
            "surface active bricks",
        )?;
        Ok(ActiveList {
            active,
            brick_map,
            num_active: w[0][0],
        })
    }

    /// Records into `enc` the flags, scan and compaction (one compute pass): the active list
    /// and the brick map, with the count left in [`Self::count`].
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record(
        &mut self,
        device: &wgpu::Device,
        enc: &mut wgpu::CommandEncoder,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
        p: &BrickPipelines,
        scan: &Pipelines,
        uniform: &wgpu::Buffer,
        particles: &wgpu::Buffer,
        particle_groups: [u32; 3],
        num_bricks: u32,
    ) -> Result<(wgpu::Buffer, wgpu::Buffer), GpuError> {
        let brick_bytes = 4 * num_bricks as u64;
        let flags = self.flags.get_owned(device, brick_bytes)?;
        let offsets = self.offsets.get_owned(device, brick_bytes)?;
        let active = self.active.get_owned(device, brick_bytes)?;
        let brick_map = self.brick_map.get_owned(device, brick_bytes)?;
        let prefix = PrefixScan::new(device, scan, &flags, &offsets, num_bricks)?;
        let mark = bind(
            device,
            &p.mark,
            "sph.surface.mark",
            &[whole(0, uniform), whole(1, particles), whole(2, &flags)],
        );
        let compact = bind(
            device,
            &p.compact,
            "sph.surface.compact",
            &[
                whole(0, uniform),
                whole(2, &flags),
                whole(3, &offsets),
                whole(4, &active),
                whole(5, &brick_map),
                whole(6, &self.num_active),
            ],
        );
        let compact_groups = groups(device, "compact", num_bricks as u64)?;
        enc.clear_buffer(&flags, 0, Some(brick_bytes.next_multiple_of(4)));
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sph.surface.bricks"),
            timestamp_writes: timestamps,
        });
        dispatch(&mut pass, &p.mark, &mark, particle_groups);
        prefix.record(scan, &mut pass);
        dispatch(&mut pass, &p.compact, &compact, compact_groups);
        Ok((active, brick_map))
    }

    /// The buffer `compact` writes the number of active bricks into (its first word).
    pub(super) fn count(&self) -> &wgpu::Buffer {
        &self.num_active
    }

    /// The active list and the brick map of the last run, if there was one.
    pub(super) fn last(&self) -> Option<(&wgpu::Buffer, &wgpu::Buffer)> {
        self.active.current().zip(self.brick_map.current())
    }
}
