//! Each cell's end, start + count (`shaders/ranges.wgsl`; CPU twin
//! `sph_core::reference::ranges`). Over the cells.

use super::{named_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;

pub(crate) struct Ranges(SinglePass);

impl GpuStage for Ranges {
    type Pipelines = wgpu::ComputePipeline;

    fn compile(device: &wgpu::Device) -> wgpu::ComputePipeline {
        named_pipeline(device, "ranges")
    }

    fn bind(s: &Bind<'_>, p: &wgpu::ComputePipeline) -> Result<Self, GpuError> {
        let b = s.buffers;
        let buffers = [
            (0, &b.params),
            (1, &b.cell_start),
            (2, &b.counts),
            (3, &b.cell_end),
        ];
        Ok(Self(s.single("ranges", p, &buffers, s.sizes.cells)))
    }

    fn record(&self, p: &wgpu::ComputePipeline, pass: &mut wgpu::ComputePass<'_>) {
        self.0.record(p, pass);
    }
}
