//! The one error type of the crate.

use sph_core::{scene::SceneError, ParamError};
use thiserror::Error;

/// What the package manager calls the software Vulkan driver (lavapipe) on Debian and Ubuntu.
pub const SOFTWARE_DRIVER_PACKAGE: &str = "mesa-vulkan-drivers";

/// Everything that can go wrong between asking for an adapter and reading particles back.
#[derive(Debug, Error)]
pub enum GpuError {
    /// wgpu sees no adapter at all for the backends asked for.
    #[error(
        "no GPU adapter found (backends: {backends}); install a Vulkan driver, or for the \
         software adapter lavapipe on Debian/Ubuntu: `apt-get install -y {SOFTWARE_DRIVER_PACKAGE} libvulkan1`"
    )]
    NoAdapter {
        /// The backends that were searched.
        backends: String,
    },
    /// `WGPU_ADAPTER_NAME` (or the name asked for) matches none of the adapters.
    #[error("no adapter name contains {name:?} (WGPU_ADAPTER_NAME); adapters seen: {seen}")]
    AdapterNotFound {
        /// The name asked for.
        name: String,
        /// The adapters there are, as "name (backend, type)".
        seen: String,
    },
    /// The adapter refused to give a device.
    #[error("adapter {adapter} refused a device: {source}")]
    RequestDevice {
        /// The adapter, described.
        adapter: String,
        /// wgpu's reason.
        source: wgpu::RequestDeviceError,
    },
    /// The scene cannot be built.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The parameters are unsound.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// A buffer or dispatch larger than the device allows.
    #[error(
        "{what} needs {needed} but this device allows {limit} (limit `{limit_name}`); use fewer particles or a coarser grid"
    )]
    TooLarge {
        /// The buffer or dispatch.
        what: String,
        /// What it needs (bytes or workgroups).
        needed: u64,
        /// What the device allows.
        limit: u64,
        /// The field of `wgpu::Limits`.
        limit_name: &'static str,
    },
    /// The device's limits are below what a pipeline of this crate needs: found before any
    /// pipeline is made (`Pipelines::new`, `SurfacePipelines::new`, `Simulation::new`).
    #[error(
        "this device's limit `{limit}` is {have}, but {needed_by} needs {needed}; make the device with at least sph_wgpu::required_limits()"
    )]
    LimitTooLow {
        /// The field of `wgpu::Limits`.
        limit: &'static str,
        /// The device's value.
        have: u64,
        /// What the pipeline needs.
        needed: u64,
        /// The entry point that needs it, with what it binds.
        needed_by: String,
    },
    /// A DFSPH step that cannot be taken (its CFL step fell below `dfsph.dt_min`).
    #[error(transparent)]
    Dfsph(#[from] sph_core::reference::DfsphError),
    /// The scene has mesh obstacles that this GPU solver cannot run (the DFSPH one runs none;
    /// the weakly compressible one at most [`crate::layout::MAX_GPU_BODIES`]).
    #[error(
        "scene '{scene}' has {count} mesh obstacle(s) that the GPU cannot simulate: {why}; run it on the CPU (`sph run --backend cpu`)"
    )]
    ObstaclesUnsupported {
        /// The scene's name.
        scene: String,
        /// How many obstacles it has.
        count: usize,
        /// What is missing.
        why: String,
    },
    /// Mapping a buffer for reading failed.
    #[error("reading back {what} failed: {message}")]
    Readback {
        /// What was read.
        what: &'static str,
        /// wgpu's message.
        message: String,
    },
}
