//! Choosing an adapter and making a device. [`choose_adapter`] is the one preference of the
//! workspace (the adapter named by `WGPU_ADAPTER_NAME`, otherwise the best real GPU, otherwise a
//! CPU adapter such as lavapipe), shared by the headless device made here ([`create_headless`],
//! used by the CLI and the tests) and the viewer's window, which first keeps the adapters that
//! can present to it.

use crate::error::GpuError;
use wgpu::{Adapter, AdapterInfo, Backends, DeviceType};

/// How to choose the adapter.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContextOptions {
    /// Backends to search. `None`: all of them (or `WGPU_BACKEND` with [`ContextOptions::from_env`]).
    pub backends: Option<Backends>,
    /// Only adapters whose name contains this (case-insensitive); [`choose_adapter`] ranks them.
    pub adapter_name: Option<String>,
}

impl ContextOptions {
    /// Options from `WGPU_BACKEND` (e.g. `vulkan`, `gl`, `metal`, `dx12`, comma-separated) and
    /// `WGPU_ADAPTER_NAME` (a part of the adapter's name, e.g. `llvmpipe` or `H100`).
    pub fn from_env() -> Self {
        Self {
            backends: Backends::from_env(),
            adapter_name: std::env::var("WGPU_ADAPTER_NAME")
                .ok()
                .filter(|s| !s.is_empty()),
        }
    }

    /// The backends to search: [`ContextOptions::backends`], or all of them.
    pub fn backends_or_all(&self) -> Backends {
        self.backends.unwrap_or(Backends::all())
    }

    /// Whether `info` is an adapter these options allow: its name contains
    /// [`ContextOptions::adapter_name`] (case-insensitive), or no name was asked for.
    pub fn allows(&self, info: &AdapterInfo) -> bool {
        self.adapter_name
            .as_ref()
            .is_none_or(|want| info.name.to_lowercase().contains(&want.to_lowercase()))
    }
}

/// A device and what it was made from.
pub struct GpuContext {
    /// The wgpu instance the adapter came from.
    pub instance: wgpu::Instance,
    /// The chosen adapter.
    pub adapter: Adapter,
    /// The device made on it.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, backend, type and driver.
    pub info: AdapterInfo,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

/// One line about an adapter: "name (backend, type, driver)".
pub fn describe(info: &AdapterInfo) -> String {
    let driver = [info.driver.as_str(), info.driver_info.as_str()]
        .iter()
        .filter(|s| !s.is_empty())
        .cloned()
        .collect::<Vec<_>>()
        .join(" ");
    format!(
        "{} ({:?}, {:?}, driver {})",
        info.name,
        info.backend,
        info.device_type,
        if driver.is_empty() { "?" } else { &driver }
    )
}

fn instance(backends: Backends) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle().with_env();
    desc.backends = backends;
    wgpu::Instance::new(desc)
}

/// Every adapter wgpu sees on `backends` (all when `None`).
pub fn list_adapters(backends: Option<Backends>) -> Vec<AdapterInfo> {
    let inst = instance(backends.unwrap_or(Backends::all()));
    pollster::block_on(inst.enumerate_adapters(backends.unwrap_or(Backends::all())))
        .iter()
        .map(Adapter::get_info)
        .collect()
}

/// Preference among adapters: real GPUs first, the CPU adapter last.
fn rank(t: DeviceType) -> u8 {
    match t {
        DeviceType::DiscreteGpu => 0,
        DeviceType::IntegratedGpu => 1,
        DeviceType::VirtualGpu => 2,
        DeviceType::Other => 3,
        DeviceType::Cpu => 4,
    }
}

/// The adapter to use of `adapters` (in wgpu's enumeration order): among those `opts` allows
/// ([`ContextOptions::allows`]), a discrete GPU before an integrated one, a virtual one, any
/// other, and the CPU adapter last; the first listed among equals. `None` when `opts` allows
/// none of them.
pub fn choose_adapter(
    adapters: impl IntoIterator<Item = Adapter>,
    opts: &ContextOptions,
) -> Option<Adapter> {
    let adapters: Vec<Adapter> = adapters.into_iter().collect();
    let infos: Vec<AdapterInfo> = adapters.iter().map(Adapter::get_info).collect();
    preferred(&infos, opts).and_then(|k| adapters.into_iter().nth(k))
}

/// The index in `infos` of the adapter [`choose_adapter`] takes.
fn preferred(infos: &[AdapterInfo], opts: &ContextOptions) -> Option<usize> {
    infos
        .iter()
        .enumerate()
        .filter(|(_, info)| opts.allows(info))
        .min_by_key(|(k, info)| (rank(info.device_type), *k))
        .map(|(k, _)| k)
}

/// A headless device chosen by [`ContextOptions::from_env`].
pub fn create_headless() -> Result<GpuContext, GpuError> {
    create_headless_with(&ContextOptions::from_env())
}

/// A headless device chosen by `opts`. The device gets the adapter's own limits (so large
/// scenes fit) and `TIMESTAMP_QUERY` where the adapter has it.
pub fn create_headless_with(opts: &ContextOptions) -> Result<GpuContext, GpuError> {
    let backends = opts.backends_or_all();
    let inst = instance(backends);
    let adapters = pollster::block_on(inst.enumerate_adapters(backends));
    if adapters.is_empty() {
        return Err(GpuError::NoAdapter {
            backends: format!("{backends:?}"),
        });
    }
    // With no name asked for every adapter is allowed, so only a name can leave none.
    let chosen = choose_adapter(adapters, opts).ok_or_else(|| GpuError::AdapterNotFound {
        name: opts.adapter_name.clone().unwrap_or_default(),
        seen: list_adapters(Some(backends))
            .iter()
            .map(describe)
            .collect::<Vec<_>>()
            .join("; "),
    })?;
    let info = chosen.get_info();
    if info.device_type == DeviceType::Cpu {
        log::info!(
            "sph-wgpu: no GPU adapter chosen, using the CPU adapter {}",
            describe(&info)
        );
    } else {
        log::info!("sph-wgpu: using adapter {}", describe(&info));
    }
    // Timestamps for `sph bench`; early depth tests for the viewer's sphere impostors.
    let features = chosen.features()
        & (wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::SHADER_EARLY_DEPTH_TEST);
    let (device, queue) = pollster::block_on(chosen.request_device(&wgpu::DeviceDescriptor {
        label: Some("sph.device"),
        required_features: features,
        required_limits: chosen.limits(),
        ..Default::default()
    }))
    .map_err(|source| GpuError::RequestDevice {
        adapter: describe(&info),
        source,
    })?;
    Ok(GpuContext {
        instance: inst,
        adapter: chosen,
        device,
        queue,
        info,
    })
}

/// Switches Mesa's device-select Vulkan layer off for this process where no Wayland session can
/// exist. The layer (`VK_LAYER_MESA_device_select`, implicit) asks the Wayland display which GPU
/// drives it, and without `XDG_RUNTIME_DIR` libwayland-client prints "error: XDG_RUNTIME_DIR is
/// invalid or not set in the environment." on each try (four times for `sph adapters`). For a
/// headless program that is no error: there is no display whose GPU to prefer. A user's own
/// choice wins: `NODEVICE_SELECT` or `MESA_VK_DEVICE_SELECT` already set leaves everything as
/// it is. Sets a process-wide variable, so call it first thing in `main`, before any thread
/// starts and before wgpu loads Vulkan (`sph` and `sph-viewer` do).
pub fn quiet_device_select() {
    let chosen = ["NODEVICE_SELECT", "MESA_VK_DEVICE_SELECT"]
        .iter()
        .any(|v| std::env::var_os(v).is_some());
    let runtime_dir = std::env::var_os("XDG_RUNTIME_DIR");
    let wayland_possible = runtime_dir.is_some_and(|d| std::path::Path::new(&d).is_dir());
    if !chosen && !wayland_possible {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// Makes every uncaptured wgpu error (a validation error of a pass, say) panic with its
/// message, so a test fails where the error happened instead of computing garbage.
pub fn panic_on_uncaptured_errors(device: &wgpu::Device) {
    device.on_uncaptured_error(std::sync::Arc::new(|e| {
        panic!("uncaptured wgpu error: {e}")
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::Backend;

    fn adapter(name: &str, device_type: DeviceType) -> AdapterInfo {
        AdapterInfo {
            name: name.to_owned(),
            ..AdapterInfo::new(device_type, Backend::Vulkan)
        }
    }

    fn named(name: &str) -> ContextOptions {
        ContextOptions {
            backends: None,
            adapter_name: Some(name.to_owned()),
        }
    }

    #[test]
    fn a_real_gpu_goes_before_the_cpu_adapter_and_the_first_listed_among_equals() {
        let infos = [
            adapter("llvmpipe (LLVM 15.0.6, 256 bits)", DeviceType::Cpu),
            adapter("Virtual", DeviceType::VirtualGpu),
            adapter("NVIDIA H100 80GB HBM3", DeviceType::DiscreteGpu),
            adapter("NVIDIA H100 80GB HBM3", DeviceType::DiscreteGpu),
            adapter("Intel(R) Graphics", DeviceType::IntegratedGpu),
        ];
        let any = ContextOptions::default();
        assert_eq!(preferred(&infos, &any), Some(2));
        assert_eq!(preferred(&infos[..2], &any), Some(1));
        assert_eq!(preferred(&infos[..1], &any), Some(0));
        assert_eq!(preferred(&[], &any), None);
    }

    #[test]
    fn a_name_keeps_the_adapters_that_contain_it_whatever_its_case() {
        let infos = [
            adapter("NVIDIA H100 80GB HBM3", DeviceType::Other),
            adapter("llvmpipe (LLVM 15.0.6, 256 bits)", DeviceType::Cpu),
            adapter("NVIDIA H100 80GB HBM3", DeviceType::DiscreteGpu),
        ];
        assert_eq!(preferred(&infos, &named("LLVMpipe")), Some(1));
        // Among the adapters of that name the ranking still holds.
        assert_eq!(preferred(&infos, &named("h100")), Some(2));
        assert_eq!(preferred(&infos, &named("no such adapter")), None);
        assert!(named("pipe").allows(&infos[1]));
        assert!(ContextOptions::default().allows(&infos[0]));
    }
}
