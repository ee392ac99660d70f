//! Accelerations of every sorted particle (`shaders/forces.wgsl`; CPU twin
//! `sph_core::reference::forces`), written with the rest of the particle to the state buffer,
//! so a step ends in sorted order. Over the particles.

use super::{named_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;

pub(crate) struct Forces(SinglePass);

impl GpuStage for Forces {
    type Pipelines = wgpu::ComputePipeline;

    fn compile(device: &wgpu::Device) -> wgpu::ComputePipeline {
        named_pipeline(device, "forces")
    }

    fn bind(s: &Bind<'_>, p: &wgpu::ComputePipeline) -> Result<Self, GpuError> {
        let b = s.buffers;
        let buffers = [
            (0, &b.params),
            (1, &b.sorted),
            (2, &b.cell_start),
            (3, &b.cell_end),
            (4, &b.particles),
        ];
        Ok(Self(s.single("forces", p, &buffers, s.sizes.particles)))
    }

    fn record(&self, p: &wgpu::ComputePipeline, pass: &mut wgpu::ComputePass<'_>) {
        self.0.record(p, pass);
    }
}
