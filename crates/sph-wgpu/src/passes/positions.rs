//! The positions by particle id, packed (`shaders/positions.wgsl`), for
//! [`crate::Simulation::read_positions`]. Not a stage of the step: recorded when the caller
//! asks. Its CPU twin is the id-ordered position array of `CpuSolver::snapshot`.

use super::{entry_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;
use crate::pipelines::shader_module;

pub(crate) struct Positions(SinglePass);

impl GpuStage for Positions {
    type Pipelines = wgpu::ComputePipeline;

    fn compile(device: &wgpu::Device) -> wgpu::ComputePipeline {
        entry_pipeline(
            device,
            &shader_module(device, "positions"),
            "positions_by_id",
        )
    }

    fn bind(s: &Bind<'_>, p: &wgpu::ComputePipeline) -> Result<Self, GpuError> {
        let b = s.buffers;
        let bindings = [(0, &b.params), (1, &b.particles), (2, &b.positions)];
        Ok(Self(s.single("positions", p, &bindings, s.sizes.particles)))
    }

    fn record(&self, p: &wgpu::ComputePipeline, pass: &mut wgpu::ComputePass<'_>) {
        self.0.record(p, pass);
    }
}
