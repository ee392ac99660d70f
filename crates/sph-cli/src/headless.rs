//! Quiet Vulkan start-up on a machine without a display.
//!
//! Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` connects to the Wayland display
//! to learn which GPU drives it; without `XDG_RUNTIME_DIR`, libwayland-client prints
//! "error: XDG_RUNTIME_DIR is invalid or not set in the environment." on each try (four times
//! for `sph adapters`). For a headless tool that is no error: there is no display whose GPU
//! to prefer. So where no Wayland session can exist, the layer is switched off for this
//! process (`NODEVICE_SELECT=1`) before wgpu loads Vulkan. A user's own choice wins:
//! `NODEVICE_SELECT` or `MESA_VK_DEVICE_SELECT` already set leaves everything as it is.

use std::path::Path;

/// Sets `NODEVICE_SELECT=1` when no Wayland session is reachable and the user chose nothing.
/// Call first thing in `main`, before any thread starts (the environment is process-wide).
pub fn quiet_device_select() {
    let chosen = ["NODEVICE_SELECT", "MESA_VK_DEVICE_SELECT"]
        .iter()
        .any(|v| std::env::var_os(v).is_some());
    let runtime_dir = std::env::var_os("XDG_RUNTIME_DIR");
    let wayland_possible = runtime_dir.is_some_and(|d| Path::new(&d).is_dir());
    if !chosen && !wayland_possible {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}
