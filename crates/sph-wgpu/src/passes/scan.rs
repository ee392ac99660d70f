//! Exclusive prefix sum of the cell counts into each cell's first sorted slot
//! (`shaders/scan.wgsl` through [`crate::scan::PrefixScan`]; CPU twin
//! `sph_core::reference::scan`).

use super::{Bind, GpuStage};
use crate::error::GpuError;
use crate::scan::{PrefixScan, ScanPipelines};

pub(crate) struct Scan(pub PrefixScan);

impl GpuStage for Scan {
    type Pipelines = ScanPipelines;

    fn compile(device: &wgpu::Device) -> ScanPipelines {
        ScanPipelines::new(device)
    }

    fn bind(s: &Bind<'_>, p: &ScanPipelines) -> Result<Self, GpuError> {
        let b = s.buffers;
        let scan =
            PrefixScan::with_pipelines(s.device, p, &b.counts, &b.cell_start, s.sizes.num_cells)?;
        Ok(Self(scan))
    }

    fn record(&self, p: &ScanPipelines, pass: &mut wgpu::ComputePass<'_>) {
        self.0.record_with(p, pass);
    }
}
