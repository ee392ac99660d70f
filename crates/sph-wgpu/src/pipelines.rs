//! The compute pipelines of every pass, compiled once per device and shared by every
//! [`crate::Simulation`] made on it.

use crate::shaders;

/// Invocations per workgroup of the particle and cell passes (WGSL `WG`).
pub const WORKGROUP: u32 = 256;

/// The compiled passes. Bind group layouts are derived from the shaders (`layout: None`).
#[derive(Clone, Debug)]
pub struct Pipelines {
    pub(crate) clear_counts: wgpu::ComputePipeline,
    pub(crate) hash_count: wgpu::ComputePipeline,
    pub(crate) scan_blocks: wgpu::ComputePipeline,
    pub(crate) add_offsets: wgpu::ComputePipeline,
    pub(crate) fill_buckets: wgpu::ComputePipeline,
    pub(crate) rank: wgpu::ComputePipeline,
    pub(crate) reorder: wgpu::ComputePipeline,
    pub(crate) ranges: wgpu::ComputePipeline,
    pub(crate) density: wgpu::ComputePipeline,
    pub(crate) forces: wgpu::ComputePipeline,
    pub(crate) integrate: wgpu::ComputePipeline,
    pub(crate) start: wgpu::ComputePipeline,
    pub(crate) diag_partials: wgpu::ComputePipeline,
    pub(crate) diag_finish: wgpu::ComputePipeline,
}

impl Pipelines {
    /// Compiles every pass for `device`.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = |name: &str| shader_module(device, name);
        let pipeline = |m: &wgpu::ShaderModule, entry: &str| compute_pipeline(device, m, "", entry);
        let hash = module("hash");
        let scan = module("scan");
        let scatter = module("scatter");
        let reorder = module("reorder");
        let ranges = module("ranges");
        let density = module("density");
        let forces = module("forces");
        let integrate = module("integrate");
        let diagnostics = module("diagnostics");
        Self {
            clear_counts: pipeline(&hash, "clear_counts"),
            hash_count: pipeline(&hash, "hash_count"),
            scan_blocks: pipeline(&scan, "scan_blocks"),
            add_offsets: pipeline(&scan, "add_offsets"),
            fill_buckets: pipeline(&scatter, "fill_buckets"),
            rank: pipeline(&scatter, "rank"),
            reorder: pipeline(&reorder, "reorder"),
            ranges: pipeline(&ranges, "ranges"),
            density: pipeline(&density, "density"),
            forces: pipeline(&forces, "forces"),
            integrate: pipeline(&integrate, "integrate"),
            start: pipeline(&integrate, "start"),
            diag_partials: pipeline(&diagnostics, "partials"),
            diag_finish: pipeline(&diagnostics, "finish"),
        }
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
