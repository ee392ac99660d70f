//! Stage 1, bounds (`shaders/surface_bounds.wgsl`; CPU twin `sph_core::surface::bounds`),
//! only for particles in a GPU buffer: an exact atomic min/max of the positions as
//! order-preserving keys, with the non-finite ones counted. The 32 bytes come back and the
//! grid is made from the box on the CPU by the reference's own code, so it is the grid the CPU
//! makes from all the positions.

use super::buffers::{bind, compile, groups, small, whole, Staging, STORAGE};
use super::params::GpuSurfaceParams;
use super::GpuSurfaceError;
use crate::pipelines::dispatch;
use glam::Vec3;
use sph_core::surface::bounds::{decode_bounds, BoundsWords, EMPTY_BOUNDS};

/// The compiled bounds pass.
#[derive(Clone, Debug)]
pub(super) struct BoundsPipelines {
    reduce: wgpu::ComputePipeline,
}

impl BoundsPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [reduce] = compile(device, "surface_bounds", ["bounds_reduce"]);
        Self { reduce }
    }
}

/// The bounds buffer ([`BoundsWords`]).
pub(super) struct Bounds {
    words: wgpu::Buffer,
    /// Whether the last reconstruction ran this stage (its input was a GPU buffer).
    ran: bool,
}

impl Bounds {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        Self {
            words: small(device, "sph.surface.bounds", 32, STORAGE),
            ran: false,
        }
    }

    /// Forgets the last run (the next reconstruction meshes positions from the CPU).
    pub(super) fn reset(&mut self) {
        self.ran = false;
    }

    /// The buffer of the last run, if the last reconstruction had one.
    pub(super) fn last(&self) -> Option<&wgpu::Buffer> {
        self.ran.then_some(&self.words)
    }

    /// The exact bounding box of the `count` positions `stride` words apart in `particles`,
    /// read back (one submission).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        p: &BoundsPipelines,
        uniform: &wgpu::Buffer,
        staging: &mut Staging,
        particles: &wgpu::Buffer,
        stride: u32,
        count: u32,
    ) -> Result<(Vec3, Vec3), GpuSurfaceError> {
        self.ran = true;
        let params = GpuSurfaceParams {
            num_particles: count,
            stride,
            ..Default::default()
        };
        queue.write_buffer(uniform, 0, bytemuck::bytes_of(&params));
        queue.write_buffer(&self.words, 0, bytemuck::cast_slice(&EMPTY_BOUNDS));
        let groups = groups(device, "bounds", count as u64)?;
        let bg = bind(
            device,
            &p.reduce,
            "sph.surface.bounds",
            &[
                whole(0, uniform),
                whole(1, particles),
                whole(2, &self.words),
            ],
        );
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.surface.bounds"),
                timestamp_writes: None,
            });
            dispatch(&mut pass, &p.reduce, &bg, groups);
        }
        let w = staging.read(device, queue, enc, &[(&self.words, 32)], "surface bounds")?;
        let words: BoundsWords = w[0][..].try_into().expect("32 bytes read");
        decode_bounds(&words).map_err(|n| GpuSurfaceError::NonFiniteParticles {
            count: n.count,
            first: n.first,
        })
    }
}
