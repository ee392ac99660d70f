//! Gathers the particles into sorted order, `sorted[k] = particles[order[k]]`
//! (`shaders/reorder.wgsl`; CPU twin `sph_core::reference::reorder`). Over the particles.

use super::{named_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;

pub(crate) struct Reorder(SinglePass);

impl GpuStage for Reorder {
    type Pipelines = wgpu::ComputePipeline;

    fn compile(device: &wgpu::Device) -> wgpu::ComputePipeline {
        named_pipeline(device, "reorder")
    }

    fn bind(s: &Bind<'_>, p: &wgpu::ComputePipeline) -> Result<Self, GpuError> {
        let b = s.buffers;
        let buffers = [
            (0, &b.params),
            (1, &b.order),
            (2, &b.particles),
            (3, &b.sorted),
        ];
        Ok(Self(s.single("reorder", p, &buffers, s.sizes.particles)))
    }

    fn record(&self, p: &wgpu::ComputePipeline, pass: &mut wgpu::ComputePass<'_>) {
        self.0.record(p, pass);
    }
}
