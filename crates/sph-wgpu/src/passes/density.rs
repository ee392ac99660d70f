//! Density, pressure and neighbour count of every sorted particle over the 27 cells around it,
//! mirror ghosts included (`shaders/density.wgsl`; CPU twin `sph_core::reference::density`).
//! In place on the sorted buffer. Over the particles.

use super::{named_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;

pub(crate) struct Density(SinglePass);

impl GpuStage for Density {
    type Pipelines = wgpu::ComputePipeline;

    fn compile(device: &wgpu::Device) -> wgpu::ComputePipeline {
        named_pipeline(device, "density")
    }

    fn bind(s: &Bind<'_>, p: &wgpu::ComputePipeline) -> Result<Self, GpuError> {
        let b = s.buffers;
        let buffers = [
            (0, &b.params),
            (1, &b.sorted),
            (2, &b.cell_start),
            (3, &b.cell_end),
            (4, &b.neighbours),
        ];
        Ok(Self(s.single("density", p, &buffers, s.sizes.particles)))
    }

    fn record(&self, p: &wgpu::ComputePipeline, pass: &mut wgpu::ComputePass<'_>) {
        self.0.record(p, pass);
    }
}
