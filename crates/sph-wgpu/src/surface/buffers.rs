//! The plumbing every surface stage shares: its shader's entry points compiled
//! ([`compile`]), buffers that grow with the frame ([`Grown`]), pools of per-window uniform
//! blocks, bind groups of whole or ranged buffers, workgroup counts, and one staging buffer
//! through which each stage's few words come back.

use super::params::GpuSurfaceParams;
use crate::error::GpuError;
use crate::pipelines::{compute_pipeline, shader_module, split_groups, WORKGROUP};
use crate::readback::map_read_with;
use crate::scan::entry;

/// The usage of the mesher's storage buffers: bound, cleared, written and read back.
pub(super) const STORAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC);

/// The entry points `entries` of `shaders/{shader}.wgsl`, compiled.
pub(super) fn compile<const N: usize>(
    device: &wgpu::Device,
    shader: &str,
    entries: [&str; N],
) -> [wgpu::ComputePipeline; N] {
    let module = shader_module(device, shader);
    entries.map(|entry| compute_pipeline(device, &module, "surface.", entry))
}

/// A buffer of a fixed size.
pub(super) fn small(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

/// A uniform block of [`GpuSurfaceParams`].
pub(super) fn uniform_block(device: &wgpu::Device, label: &str) -> wgpu::Buffer {
    small(
        device,
        label,
        std::mem::size_of::<GpuSurfaceParams>() as u64,
        wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
    )
}

/// A buffer that is replaced by a larger one when a frame needs more.
pub(super) struct Grown {
    label: &'static str,
    usage: wgpu::BufferUsages,
    /// Bound in windows (ranges), so only `max_buffer_size` bounds its size.
    windowed: bool,
    buffer: Option<wgpu::Buffer>,
}

impl Grown {
    pub(super) fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            label,
            usage,
            windowed: false,
            buffer: None,
        }
    }

    /// A storage buffer bound whole.
    pub(super) fn storage(label: &'static str) -> Self {
        Self::new(label, STORAGE)
    }

    /// A storage buffer bound in windows.
    pub(super) fn windowed(label: &'static str) -> Self {
        Self {
            windowed: true,
            ..Self::storage(label)
        }
    }

    /// The buffer as last grown (`None` before its first use).
    pub(super) fn current(&self) -> Option<&wgpu::Buffer> {
        self.buffer.as_ref()
    }

    /// The buffer, at least `bytes` long (a quarter more when it grows, so that slowly
    /// growing frames do not reallocate every time).
    pub(super) fn get(
        &mut self,
        device: &wgpu::Device,
        bytes: u64,
    ) -> Result<&wgpu::Buffer, GpuError> {
        let bytes = bytes.max(16).next_multiple_of(16);
        let limits = device.limits();
        let bound_whole = self.usage.contains(wgpu::BufferUsages::STORAGE) && !self.windowed;
        let limit = if bound_whole {
            limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size)
        } else {
            limits.max_buffer_size
        };
        if bytes > limit {
            return Err(GpuError::TooLarge {
                what: format!("the surface buffer {} ({bytes} bytes)", self.label),
                needed: bytes,
                limit,
                limit_name: if bound_whole {
                    "max_storage_buffer_binding_size"
                } else {
                    "max_buffer_size"
                },
            });
        }
        if self.buffer.as_ref().is_none_or(|b| b.size() < bytes) {
            let size = (bytes + bytes / 4)
                .next_multiple_of(16)
                .min(limit / 16 * 16);
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: size.max(bytes),
                usage: self.usage,
                mapped_at_creation: false,
            }));
        }
        Ok(self.buffer.as_ref().expect("made above"))
    }

    /// As [`Self::get`], a handle of its own (so that several may be held at once).
    pub(super) fn get_owned(
        &mut self,
        device: &wgpu::Device,
        bytes: u64,
    ) -> Result<wgpu::Buffer, GpuError> {
        self.get(device, bytes).cloned()
    }
}

/// Uniform blocks, one per window of the last mesh that needed several, kept for the next.
pub(super) struct UniformPool {
    label: &'static str,
    blocks: Vec<wgpu::Buffer>,
}

impl UniformPool {
    pub(super) fn new(label: &'static str) -> Self {
        Self {
            label,
            blocks: Vec::new(),
        }
    }

    /// One block per entry of `params`, each written with it.
    pub(super) fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        params: impl ExactSizeIterator<Item = GpuSurfaceParams>,
    ) -> Vec<wgpu::Buffer> {
        let n = params.len();
        while self.blocks.len() < n {
            self.blocks.push(uniform_block(device, self.label));
        }
        for (u, p) in self.blocks.iter().zip(params) {
            queue.write_buffer(u, 0, bytemuck::bytes_of(&p));
        }
        self.blocks[..n].to_vec()
    }
}

/// Workgroups of [`WORKGROUP`] invocations for `threads` invocations, split over y past the
/// per-dimension limit.
pub(super) fn groups(
    device: &wgpu::Device,
    what: &str,
    threads: u64,
) -> Result<[u32; 3], GpuError> {
    let max = device.limits().max_compute_workgroups_per_dimension;
    let groups = threads.div_ceil(WORKGROUP as u64);
    u32::try_from(groups)
        .ok()
        .and_then(|g| split_groups(g, max))
        .ok_or_else(|| GpuError::TooLarge {
            what: format!("the surface pass {what} ({threads} invocations)"),
            needed: groups,
            limit: max as u64 * max as u64,
            limit_name: "max_compute_workgroups_per_dimension²",
        })
}

/// One binding of a bind group: a buffer whole, or a range of it (offset, size in bytes).
#[derive(Clone, Copy)]
pub(super) struct Bound<'a> {
    binding: u32,
    buffer: &'a wgpu::Buffer,
    range: Option<(u64, u64)>,
}

/// `buffer` bound whole at `binding`.
pub(super) fn whole(binding: u32, buffer: &wgpu::Buffer) -> Bound<'_> {
    Bound {
        binding,
        buffer,
        range: None,
    }
}

/// (offset, size) bytes of `buffer` bound at `binding`.
pub(super) fn part(binding: u32, buffer: &wgpu::Buffer, range: (u64, u64)) -> Bound<'_> {
    Bound {
        binding,
        buffer,
        range: Some(range),
    }
}

/// A bind group of `pipeline`'s layout 0.
pub(super) fn bind(
    device: &wgpu::Device,
    pipeline: &wgpu::ComputePipeline,
    label: &str,
    bound: &[Bound<'_>],
) -> wgpu::BindGroup {
    let entries: Vec<_> = bound
        .iter()
        .map(|b| match b.range {
            None => entry(b.binding, b.buffer),
            Some((offset, size)) => wgpu::BindGroupEntry {
                binding: b.binding,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: b.buffer,
                    offset,
                    size: std::num::NonZeroU64::new(size),
                }),
            },
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    })
}

/// The submissions and read-backs of one reconstruction (see
/// [`SurfaceStats`](super::SurfaceStats)): every submission of the mesher goes through
/// [`Staging`], which counts them, so the one-submission claim is checked, not assumed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Traffic {
    pub(super) submissions: u32,
    pub(super) read_backs: u32,
}

/// The staging buffer the stages read their results through (grown to the largest), and the
/// count of submissions and read-backs.
pub(super) struct Staging(Grown, pub(super) Traffic);

impl Staging {
    pub(super) fn new() -> Self {
        Self(
            Grown::new(
                "sph.surface.staging",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            Traffic::default(),
        )
    }

    /// Submits `enc` with nothing to read back, counted.
    pub(super) fn submit(&mut self, queue: &wgpu::Queue, enc: wgpu::CommandEncoder) {
        self.1.submissions += 1;
        queue.submit([enc.finish()]);
    }

    /// Copies `parts` (buffer, bytes from its start) into the staging buffer, submits `enc`,
    /// and returns each part's words.
    pub(super) fn read(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        enc: wgpu::CommandEncoder,
        parts: &[(&wgpu::Buffer, u64)],
        what: &'static str,
    ) -> Result<Vec<Vec<u32>>, GpuError> {
        self.read_with(device, queue, enc, parts, what, |bytes| {
            bytes
                .iter()
                .map(|b| bytemuck::pod_collect_to_vec(b))
                .collect()
        })
    }

    /// As [`Self::read`], with no work of its own to submit first.
    pub(super) fn read_now(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        parts: &[(&wgpu::Buffer, u64)],
        what: &'static str,
    ) -> Result<Vec<Vec<u32>>, GpuError> {
        let enc = device.create_command_encoder(&Default::default());
        self.read(device, queue, enc, parts, what)
    }

    /// As [`Self::read`], but hands each part's mapped bytes to `f`.
    pub(super) fn read_with<R>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut enc: wgpu::CommandEncoder,
        parts: &[(&wgpu::Buffer, u64)],
        what: &'static str,
        f: impl FnOnce(Vec<&[u8]>) -> R,
    ) -> Result<R, GpuError> {
        let total: u64 = parts.iter().map(|p| p.1).sum();
        let staging = self.0.get_owned(device, total)?;
        let mut at = 0;
        for &(buf, bytes) in parts {
            if bytes > 0 {
                enc.copy_buffer_to_buffer(buf, 0, &staging, at, bytes);
            }
            at += bytes;
        }
        self.submit(queue, enc);
        self.1.read_backs += 1;
        map_read_with(device, &staging, total, what, |view| {
            let mut rest = view;
            let split = parts
                .iter()
                .map(|&(_, bytes)| {
                    let (part, tail) = rest.split_at(bytes as usize);
                    rest = tail;
                    part
                })
                .collect();
            f(split)
        })
    }
}
