//! The window's GPU: the adapter [`choose_adapter`] prefers among those that can present to the
//! window, a device with that adapter's own limits, and the window's surface configured on it.

use super::console;
use crate::renderer::Renderer;
use anyhow::{anyhow, bail, Context as _, Result};
use sph_wgpu::context::{choose_adapter, describe, ContextOptions};
use winit::dpi::PhysicalSize;

/// The adapter, device and queue the window draws with.
pub(super) struct Gpu {
    pub(super) adapter: wgpu::Adapter,
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
}

impl Gpu {
    /// A device on the adapter that can present to `surface` and run the renderer.
    pub(super) fn for_surface(
        instance: &wgpu::Instance,
        surface: &wgpu::Surface<'_>,
    ) -> Result<Self> {
        let adapter = adapter_for(instance, surface)?;
        console(&format!("adapter {}", describe(&adapter.get_info())));
        Renderer::check_adapter(&adapter)?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sph.viewer.device"),
            required_features: adapter.features() & wgpu::Features::SHADER_EARLY_DEPTH_TEST,
            // The adapter's own limits, so large scenes fit as they do headless.
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .context("requesting a device")?;
        Ok(Self {
            adapter,
            device,
            queue,
        })
    }

    /// Configures `surface` for `size`: an sRGB format, presented with Fifo (vsync).
    pub(super) fn configure(
        &self,
        surface: &wgpu::Surface<'_>,
        size: PhysicalSize<u32>,
    ) -> Result<wgpu::SurfaceConfiguration> {
        let caps = surface.get_capabilities(&self.adapter);
        // An sRGB target: the shaders write linear colour.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the surface offers no format"))?;
        let mut config = surface
            .get_default_config(&self.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| anyhow!("the adapter cannot present to this surface"))?;
        config.format = format;
        config.present_mode = wgpu::PresentMode::Fifo;
        surface.configure(&self.device, &config);
        console(&format!(
            "window {}x{}, surface {:?}, present mode {:?}",
            config.width, config.height, config.format, config.present_mode
        ));
        Ok(config)
    }
}

fn no_adapter_help(what: &str) -> String {
    format!(
        "{what}; install a Vulkan driver, or the software adapter lavapipe \
         (`apt-get install -y {} libvulkan1` on Debian/Ubuntu). `sph-viewer --screenshot FILE.png` \
         renders without a window (it too needs an adapter); `sph run --backend cpu` simulates \
         with none",
        sph_wgpu::error::SOFTWARE_DRIVER_PACKAGE
    )
}

/// The adapter [`choose_adapter`] prefers among those that can present to `surface`.
fn adapter_for(instance: &wgpu::Instance, surface: &wgpu::Surface<'_>) -> Result<wgpu::Adapter> {
    let opts = ContextOptions::from_env();
    let backends = opts.backends_or_all();
    let all = pollster::block_on(instance.enumerate_adapters(backends));
    if all.is_empty() {
        bail!(no_adapter_help(&format!(
            "no GPU adapter found (backends {backends:?})"
        )));
    }
    let seen: Vec<String> = all.iter().map(|a| describe(&a.get_info())).collect();
    let presenting = all.into_iter().filter(|a| a.is_surface_supported(surface));
    choose_adapter(presenting, &opts).ok_or_else(|| {
        anyhow!(no_adapter_help(&format!(
            "no adapter can present to this window{}; adapters seen: {}",
            opts.adapter_name
                .as_ref()
                .map(|n| format!(" with a name containing {n:?} (WGPU_ADAPTER_NAME)"))
                .unwrap_or_default(),
            seen.join("; ")
        )))
    })
}
