//! Deterministic counting-sort scatter (`shaders/scatter.wgsl`; CPU twin
//! `sph_core::reference::scatter`): `fill_buckets` drops each particle into its cell's range at
//! its arrival slot, `rank` places it by its rank among the cell's particles by index, so the
//! order is the stable counting sort whatever order the atomics of the hash ran in. Each cell's
//! end comes from the next cell's start, so each entry point binds four storage buffers.

use super::{entry_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;
use crate::pipelines::shader_module;

#[derive(Clone, Debug)]
pub(crate) struct ScatterPipelines {
    fill_buckets: wgpu::ComputePipeline,
    rank: wgpu::ComputePipeline,
}

pub(crate) struct Scatter {
    fill_buckets: SinglePass,
    rank: SinglePass,
}

impl GpuStage for Scatter {
    type Pipelines = ScatterPipelines;

    fn compile(device: &wgpu::Device) -> ScatterPipelines {
        let module = shader_module(device, "scatter");
        ScatterPipelines {
            fill_buckets: entry_pipeline(device, &module, "fill_buckets"),
            rank: entry_pipeline(device, &module, "rank"),
        }
    }

    fn bind(s: &Bind<'_>, p: &ScatterPipelines) -> Result<Self, GpuError> {
        let b = s.buffers;
        let fill = [
            (0, &b.params),
            (1, &b.hashes),
            (2, &b.slot),
            (3, &b.cell_start),
            (5, &b.bucket),
        ];
        let rank = [
            (0, &b.params),
            (1, &b.hashes),
            (3, &b.cell_start),
            (5, &b.bucket),
            (6, &b.order),
        ];
        Ok(Self {
            fill_buckets: s.single("fill_buckets", &p.fill_buckets, &fill, s.sizes.particles),
            rank: s.single("rank", &p.rank, &rank, s.sizes.particles),
        })
    }

    fn record(&self, p: &ScatterPipelines, pass: &mut wgpu::ComputePass<'_>) {
        self.fill_buckets.record(&p.fill_buckets, pass);
        self.rank.record(&p.rank, pass);
    }
}
