//! Cell hash and histogram (`shaders/hash.wgsl`; CPU twin `sph_core::reference::hash`): each
//! particle's cell hash, its arrival slot in the cell, and the per-cell counts, which a
//! dispatch over the cells clears first (so a whole step fits one compute pass).

use super::{entry_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;
use crate::pipelines::shader_module;

#[derive(Clone, Debug)]
pub(crate) struct HashPipelines {
    clear_counts: wgpu::ComputePipeline,
    hash_count: wgpu::ComputePipeline,
}

pub(crate) struct Hash {
    clear_counts: SinglePass,
    hash_count: SinglePass,
}

impl GpuStage for Hash {
    type Pipelines = HashPipelines;

    fn compile(device: &wgpu::Device) -> HashPipelines {
        let module = shader_module(device, "hash");
        HashPipelines {
            clear_counts: entry_pipeline(device, &module, "clear_counts"),
            hash_count: entry_pipeline(device, &module, "hash_count"),
        }
    }

    fn bind(s: &Bind<'_>, p: &HashPipelines) -> Result<Self, GpuError> {
        let b = s.buffers;
        let counts = [(0, &b.params), (3, &b.counts)];
        let hash = [
            (0, &b.params),
            (1, &b.particles),
            (2, &b.hashes),
            (3, &b.counts),
            (4, &b.slot),
        ];
        Ok(Self {
            clear_counts: s.single("clear_counts", &p.clear_counts, &counts, s.sizes.cells),
            hash_count: s.single("hash", &p.hash_count, &hash, s.sizes.particles),
        })
    }

    fn record(&self, p: &HashPipelines, pass: &mut wgpu::ComputePass<'_>) {
        self.clear_counts.record(&p.clear_counts, pass);
        self.hash_count.record(&p.hash_count, pass);
    }
}
