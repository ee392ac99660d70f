//! Copying a buffer back to the CPU.

use crate::error::GpuError;
use bytemuck::Pod;

/// Reads `count` values of `T` from `buffer` at byte `offset` (the buffer needs `COPY_SRC`).
pub fn read_buffer<T: Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &wgpu::Buffer,
    offset: u64,
    count: usize,
    what: &'static str,
) -> Result<Vec<T>, GpuError> {
    let bytes = (count * std::mem::size_of::<T>()) as u64;
    if bytes == 0 {
        return Ok(Vec::new());
    }
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sph.readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("sph.readback"),
    });
    enc.copy_buffer_to_buffer(buffer, offset, &staging, 0, bytes);
    queue.submit([enc.finish()]);
    map_and_read(device, &staging, bytes, what)
}

/// Maps the first `bytes` of a `MAP_READ` buffer (after its copy was submitted) and returns
/// them. Only those bytes: a staging buffer grown for a large mesh is reused for small
/// read-backs, and copying all of it each time cost tens of milliseconds on an H200.
pub(crate) fn map_and_read<T: Pod>(
    device: &wgpu::Device,
    staging: &wgpu::Buffer,
    bytes: u64,
    what: &'static str,
) -> Result<Vec<T>, GpuError> {
    map_read_with(device, staging, bytes, what, bytemuck::pod_collect_to_vec)
}

/// As [`map_and_read`], but hands the mapped bytes to `f`, so that a caller splitting them
/// into several arrays copies each byte once.
pub(crate) fn map_read_with<R>(
    device: &wgpu::Device,
    staging: &wgpu::Buffer,
    bytes: u64,
    what: &'static str,
    f: impl FnOnce(&[u8]) -> R,
) -> Result<R, GpuError> {
    if bytes == 0 {
        return Ok(f(&[]));
    }
    let fail = |message: String| GpuError::Readback { what, message };
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| fail(e.to_string()))?;
    rx.recv()
        .map_err(|e| fail(e.to_string()))?
        .map_err(|e| fail(e.to_string()))?;
    let out = {
        let view = staging
            .get_mapped_range(..bytes)
            .map_err(|e| fail(e.to_string()))?;
        f(&view)
    };
    staging.unmap();
    Ok(out)
}
