//! The compute pipelines of every pass, compiled once per device and shared by every
//! [`crate::Simulation`] made on it, and the helpers that compile and dispatch them.

use crate::error::GpuError;
use crate::passes::{BoundaryPipelines, Diagnostics, GpuStage, Positions, StagePipelines};
use crate::{requirements, shaders};

/// Invocations per workgroup of the particle and cell passes (WGSL `WG`).
pub const WORKGROUP: u32 = 256;

/// The compiled stages (`src/passes/`), the diagnostics and the positions' read-back. Bind
/// group layouts are derived from the shaders (`layout: None`).
#[derive(Clone, Debug)]
pub struct Pipelines {
    pub(crate) stages: StagePipelines,
    pub(crate) diagnostics: <Diagnostics as GpuStage>::Pipelines,
    pub(crate) positions: <Positions as GpuStage>::Pipelines,
    pub(crate) boundary: BoundaryPipelines,
}

impl Pipelines {
    /// Compiles every pass for `device`, once its limits were checked against what every
    /// entry point of the solver's shaders needs ([`crate::solver_limits`]): a device below
    /// them gets [`GpuError::LimitTooLow`], naming the limit, and nothing is compiled. (The
    /// crate docs' example runs it.)
    pub fn new(device: &wgpu::Device) -> Result<Self, GpuError> {
        Self::check(device)?;
        Ok(Self {
            stages: StagePipelines::compile(device),
            diagnostics: Diagnostics::compile(device),
            positions: Positions::compile(device),
            boundary: BoundaryPipelines::compile(device),
        })
    }

    /// Checks `device`'s limits against what the solver's shaders need.
    pub(crate) fn check(device: &wgpu::Device) -> Result<(), GpuError> {
        requirements::check(&device.limits(), requirements::solver_needs())
    }
}

/// Workgroup counts for `groups` workgroups, split over x and y when `groups` passes the
/// per-dimension limit (the shaders rebuild the linear index from both). `None` when even
/// the split does not fit.
pub(crate) fn split_groups(groups: u32, max_per_dim: u32) -> Option<[u32; 3]> {
    if groups == 0 {
        return Some([0, 0, 0]);
    }
    let x = groups.min(max_per_dim);
    let y = groups.div_ceil(x);
    (y <= max_per_dim).then_some([x, y, 1])
}

/// Records one dispatch; a zero-sized one records nothing.
pub(crate) fn dispatch(
    pass: &mut wgpu::ComputePass<'_>,
    pipeline: &wgpu::ComputePipeline,
    bind_group: &wgpu::BindGroup,
    groups: [u32; 3],
) {
    if groups[0] == 0 {
        return;
    }
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, bind_group, &[]);
    pass.dispatch_workgroups(groups[0], groups[1], groups[2]);
}

/// The module of one of the crate's resolved shaders (`shaders::source`), labelled by name.
pub(crate) fn shader_module(device: &wgpu::Device, name: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&format!("sph.shader.{name}")),
        source: wgpu::ShaderSource::Wgsl(shaders::source(name).into()),
    })
}

/// A compute pipeline of `entry` in `module` with the layout derived from the shader, labelled
/// `sph.pipeline.{prefix}{entry}`.
pub(crate) fn compute_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    prefix: &str,
    entry: &str,
) -> wgpu::ComputePipeline {
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(&format!("sph.pipeline.{prefix}{entry}")),
        layout: None,
        module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::split_groups;

    #[test]
    fn dispatches_split_over_y_past_the_limit() {
        assert_eq!(split_groups(0, 65535), Some([0, 0, 0]));
        assert_eq!(split_groups(10, 65535), Some([10, 1, 1]));
        assert_eq!(split_groups(65536, 65535), Some([65535, 2, 1]));
        let [x, y, _] = split_groups(1_000_000, 1000).unwrap();
        assert!(x * y >= 1_000_000 && x <= 1000 && y <= 1000);
        assert_eq!(split_groups(1_000_001, 1000), None);
    }
}
