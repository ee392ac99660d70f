//! Leapfrog kick and drift with the walls (`shaders/integrate.wgsl`; CPU twin
//! `sph_core::reference::integrate`), and the leapfrog's start v^{−½} = v⁰ − ½ a⁰ Δt, run once
//! after the first evaluation. Over the particles, in place on the state buffer.

use super::{entry_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;
use crate::pipelines::shader_module;

#[derive(Clone, Debug)]
pub(crate) struct IntegratePipelines {
    integrate: wgpu::ComputePipeline,
    start: wgpu::ComputePipeline,
}

pub(crate) struct Integrate {
    integrate: SinglePass,
    start: SinglePass,
}

impl Integrate {
    /// Records the leapfrog's start (not part of [`GpuStage::record`]: it runs once).
    pub fn record_start(&self, p: &IntegratePipelines, pass: &mut wgpu::ComputePass<'_>) {
        self.start.record(&p.start, pass);
    }
}

impl GpuStage for Integrate {
    type Pipelines = IntegratePipelines;

    fn compile(device: &wgpu::Device) -> IntegratePipelines {
        let module = shader_module(device, "integrate");
        IntegratePipelines {
            integrate: entry_pipeline(device, &module, "integrate"),
            start: entry_pipeline(device, &module, "start"),
        }
    }

    fn bind(s: &Bind<'_>, p: &IntegratePipelines) -> Result<Self, GpuError> {
        let b = s.buffers;
        let state = [(0, &b.params), (1, &b.particles)];
        Ok(Self {
            integrate: s.single("integrate", &p.integrate, &state, s.sizes.particles),
            start: s.single("start", &p.start, &state, s.sizes.particles),
        })
    }

    fn record(&self, p: &IntegratePipelines, pass: &mut wgpu::ComputePass<'_>) {
        self.integrate.record(&p.integrate, pass);
    }
}
