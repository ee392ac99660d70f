//! Gathers the particles into sorted order, `sorted[k] = particles[order[k]]`
//! (`shaders/reorder.wgsl`; CPU twin `sph_core::reference::reorder`), into the sorted copy's
//! layout: `reorder` writes the split copy (`sorted_pos`, `sorted_vel`) that the weakly
//! compressible stages read, `reorder_whole` whole particles for DFSPH. Over the particles.

use super::{entry_pipeline, Bind, GpuStage, SinglePass};
use crate::error::GpuError;
use crate::pipelines::shader_module;
use crate::simulation::SortedLayout;

#[derive(Clone, Debug)]
pub(crate) struct ReorderPipelines {
    split: wgpu::ComputePipeline,
    whole: wgpu::ComputePipeline,
}

/// The gather into the scene's layout.
pub(crate) struct Reorder {
    pass: SinglePass,
    layout: SortedLayout,
}

impl GpuStage for Reorder {
    type Pipelines = ReorderPipelines;

    fn compile(device: &wgpu::Device) -> ReorderPipelines {
        let module = shader_module(device, "reorder");
        ReorderPipelines {
            split: entry_pipeline(device, &module, "reorder"),
            whole: entry_pipeline(device, &module, "reorder_whole"),
        }
    }

    fn bind(s: &Bind<'_>, p: &ReorderPipelines) -> Result<Self, GpuError> {
        let b = s.buffers;
        let input = [(0, &b.params), (1, &b.order), (2, &b.particles)];
        let groups = s.sizes.particles;
        let (pass, layout) = match &b.sorted_whole {
            Some(whole) => {
                let bindings = [input[0], input[1], input[2], (5, whole)];
                let pass = s.single("reorder_whole", &p.whole, &bindings, groups);
                (pass, SortedLayout::Whole)
            }
            None => {
                let bindings = [
                    input[0],
                    input[1],
                    input[2],
                    (3, &b.sorted_pos),
                    (4, &b.sorted_vel),
                ];
                let pass = s.single("reorder", &p.split, &bindings, groups);
                (pass, SortedLayout::Split)
            }
        };
        Ok(Self { pass, layout })
    }

    fn record(&self, p: &ReorderPipelines, pass: &mut wgpu::ComputePass<'_>) {
        let pipeline = match self.layout {
            SortedLayout::Split => &p.split,
            SortedLayout::Whole => &p.whole,
        };
        self.pass.record(pipeline, pass);
    }
}
