//! Which solver runs a simulation, and the GPU device, chosen as the `sph` command chooses
//! them: `gpu` takes the adapter of `WGPU_ADAPTER_NAME` / `WGPU_BACKEND`, else the best GPU,
//! else a CPU adapter (lavapipe); `auto` takes a hardware GPU when there is one (or the
//! adapter named in `WGPU_ADAPTER_NAME`), and otherwise the CPU reference, which is faster
//! than a software adapter on the same cores.

use crate::errors::{gpu_error, value_error};
use pyo3::PyResult;
use sph_wgpu::{ContextOptions, GpuContext};
use wgpu::DeviceType;

/// The `backend=` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendKind {
    Cpu,
    Gpu,
    Auto,
}

impl BackendKind {
    /// Parses `backend=`; a bad name is a `ValueError` listing the good ones.
    pub fn parse(name: &str) -> PyResult<Self> {
        match name {
            "cpu" => Ok(Self::Cpu),
            "gpu" => Ok(Self::Gpu),
            "auto" => Ok(Self::Auto),
            other => Err(value_error(format!(
                "backend {other:?} is not one of 'cpu', 'gpu', 'auto'"
            ))),
        }
    }
}

/// The adapter options: the environment's (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`), with the
/// name replaced by `adapter` when one is given.
fn options(adapter: Option<&str>) -> ContextOptions {
    let mut opts = ContextOptions::from_env();
    if let Some(name) = adapter {
        opts.adapter_name = Some(name.to_owned());
    }
    opts
}

/// The device for `kind`: `None` means the CPU reference.
pub fn open(kind: BackendKind, adapter: Option<&str>) -> PyResult<Option<GpuContext>> {
    match kind {
        BackendKind::Cpu => Ok(None),
        BackendKind::Gpu => sph_wgpu::create_headless_with(&options(adapter))
            .map(Some)
            .map_err(gpu_error),
        BackendKind::Auto => {
            let opts = options(adapter);
            let named = opts.adapter_name.is_some();
            Ok(sph_wgpu::create_headless_with(&opts)
                .ok()
                .filter(|ctx| named || ctx.info.device_type != DeviceType::Cpu))
        }
    }
}
