//! Copying buffers back to the CPU. A read is two halves: the copy into a staging buffer,
//! submitted at once together with the mapping request (`PendingRead::submit`), and a future
//! that resolves when wgpu's map callback has run (`PendingRead::read`). An app with an
//! executor awaits the future; the blocking calls poll the device until the callback has run
//! and then take the result through `pollster` (`PendingRead::wait`).
//!
//! On native backends the callback runs inside `device.poll`, so something must poll the
//! device while a future is awaited (an app's frame loop calling
//! `device.poll(wgpu::PollType::Poll)`, or a thread waiting on it); in a browser the runtime
//! does.

use crate::error::GpuError;
use bytemuck::Pod;
use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll, Waker};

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
    let enc = device.create_command_encoder(&Default::default());
    PendingRead::submit(device, queue, enc, &[(buffer, offset, bytes)], what)
        .wait(device, bytemuck::pod_collect_to_vec)
}

/// The outcome of a `map_async` call, filled in by its callback.
#[derive(Default)]
struct MapSlot {
    result: Option<Result<(), wgpu::BufferAsyncError>>,
    waker: Option<Waker>,
}

/// Resolves when the map callback of a buffer has run.
struct Mapped(Arc<Mutex<MapSlot>>);

impl Mapped {
    /// Asks for the first `bytes` of `staging` to be mapped for reading.
    fn request(staging: &wgpu::Buffer, bytes: u64) -> Self {
        let slot = Arc::new(Mutex::new(MapSlot::default()));
        let filled = Arc::clone(&slot);
        staging.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
            let mut s = filled.lock().unwrap_or_else(PoisonError::into_inner);
            s.result = Some(r);
            if let Some(w) = s.waker.take() {
                w.wake();
            }
        });
        Self(slot)
    }
}

impl Future for Mapped {
    type Output = Result<(), wgpu::BufferAsyncError>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let mut s = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        match s.result.take() {
            Some(r) => Poll::Ready(r),
            None => {
                s.waker = Some(cx.waker().clone());
                Poll::Pending
            }
        }
    }
}

/// A staging buffer whose copies were submitted and whose mapping was asked for.
pub(crate) struct PendingRead {
    /// `None` when there is nothing to read.
    staging: Option<(wgpu::Buffer, Mapped)>,
    bytes: u64,
    what: &'static str,
}

impl PendingRead {
    /// Records into `encoder` (after what it already holds) the copies of `parts`, each
    /// (buffer, byte offset, bytes), one after the other into one new staging buffer, submits
    /// it and asks for the mapping. Offsets and sizes are multiples of 4.
    pub fn submit(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut encoder: wgpu::CommandEncoder,
        parts: &[(&wgpu::Buffer, u64, u64)],
        what: &'static str,
    ) -> Self {
        let bytes: u64 = parts.iter().map(|p| p.2).sum();
        if bytes == 0 {
            queue.submit([encoder.finish()]);
            return Self {
                staging: None,
                bytes,
                what,
            };
        }
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph.readback"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut at = 0;
        for &(buffer, offset, size) in parts {
            if size > 0 {
                encoder.copy_buffer_to_buffer(buffer, offset, &staging, at, size);
            }
            at += size;
        }
        queue.submit([encoder.finish()]);
        let mapped = Mapped::request(&staging, bytes);
        Self {
            staging: Some((staging, mapped)),
            bytes,
            what,
        }
    }

    /// Waits for the mapping without blocking and hands the bytes (the parts one after the
    /// other) to `f`.
    pub async fn read<R>(self, f: impl FnOnce(&[u8]) -> R) -> Result<R, GpuError> {
        let Some((staging, mapped)) = self.staging else {
            return Ok(f(&[]));
        };
        finish(&staging, self.bytes, mapped, self.what, f).await
    }

    /// Polls `device` until the copies are done, then [`PendingRead::read`].
    pub fn wait<R>(self, device: &wgpu::Device, f: impl FnOnce(&[u8]) -> R) -> Result<R, GpuError> {
        if self.staging.is_some() {
            poll(device, self.what)?;
        }
        pollster::block_on(self.read(f))
    }
}

/// Polls `device` until its submitted work is done and the map callbacks have run.
pub(crate) fn poll(device: &wgpu::Device, what: &'static str) -> Result<(), GpuError> {
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map(|_| ())
        .map_err(|e| GpuError::Readback {
            what,
            message: e.to_string(),
        })
}

async fn finish<R>(
    staging: &wgpu::Buffer,
    bytes: u64,
    mapped: Mapped,
    what: &'static str,
    f: impl FnOnce(&[u8]) -> R,
) -> Result<R, GpuError> {
    let fail = |message: String| GpuError::Readback { what, message };
    mapped.await.map_err(|e| fail(e.to_string()))?;
    let out = {
        let view = staging
            .get_mapped_range(..bytes)
            .map_err(|e| fail(e.to_string()))?;
        f(&view)
    };
    staging.unmap();
    Ok(out)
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
    let mapped = Mapped::request(staging, bytes);
    poll(device, what)?;
    pollster::block_on(finish(staging, bytes, mapped, what, f))
}
