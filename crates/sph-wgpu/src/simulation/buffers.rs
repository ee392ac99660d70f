//! The buffers of one scene that the stages share: the parameter block, the state buffer, the
//! sorted copy and the per-particle and per-cell `u32` arrays. (A stage's private scratch,
//! such as the diagnostics' records, lives in its stage.)
//!
//! The sorted copy, which reorder writes and every neighbour loop reads, is split
//! ([`SortedLayout::Split`]): `sorted_pos` (x, ρ) and `sorted_vel` (v^{n−½}, the id's bits),
//! 32 bytes a particle where a whole [`GpuParticle`] took 48, and a candidate's position and
//! density one 16-byte read (layout in `shaders/shared/common.wgsl`). DFSPH keeps its
//! solves' state in the particle's `acc` and works on whole particles
//! ([`SortedLayout::Whole`]).

use crate::layout::{GpuParams, GpuParticle, SORTED_VEC4_BYTES};
use sph_core::scene::InitialParticle;
use wgpu::util::DeviceExt;

/// How the sorted copy is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SortedLayout {
    /// `sorted_pos` and `sorted_vel`, what the weakly compressible stages read.
    Split,
    /// `sorted_whole`, whole particles, what the DFSPH passes read and write.
    Whole,
}

/// The shared buffers, by the name the shaders bind them under.
pub(crate) struct Buffers {
    pub params: wgpu::Buffer,
    pub particles: wgpu::Buffer,
    /// (x, ρ) of each sorted slot (one `vec4<f32>`; one of them in the `Whole` layout, where
    /// only the weakly compressible stages' bind groups, never recorded, name it).
    pub sorted_pos: wgpu::Buffer,
    /// (v^{n−½}, the id's bits) of each sorted slot (as `sorted_pos`).
    pub sorted_vel: wgpu::Buffer,
    /// Whole particles in sorted order: present in, and only in, the `Whole` layout.
    pub sorted_whole: Option<wgpu::Buffer>,
    pub hashes: wgpu::Buffer,
    pub slot: wgpu::Buffer,
    pub bucket: wgpu::Buffer,
    pub order: wgpu::Buffer,
    pub neighbours: wgpu::Buffer,
    pub counts: wgpu::Buffer,
    pub cell_start: wgpu::Buffer,
    pub cell_end: wgpu::Buffer,
    /// The positions by id, packed (three f32 a particle), that `read_positions` copies.
    pub positions: wgpu::Buffer,
}

impl Buffers {
    /// Bytes of every shared buffer.
    pub fn bytes(&self) -> u64 {
        [
            &self.params,
            &self.particles,
            &self.sorted_pos,
            &self.sorted_vel,
            &self.hashes,
            &self.slot,
            &self.bucket,
            &self.order,
            &self.neighbours,
            &self.counts,
            &self.cell_start,
            &self.cell_end,
            &self.positions,
        ]
        .iter()
        .map(|b| b.size())
        .sum::<u64>()
            + self.sorted_whole.as_ref().map_or(0, wgpu::Buffer::size)
    }

    /// The whole-particle sorted copy of the `Whole` layout (DFSPH's).
    pub fn whole(&self) -> &wgpu::Buffer {
        self.sorted_whole
            .as_ref()
            .expect("the whole-particle sorted copy exists in the Whole layout, which DFSPH makes")
    }

    /// The buffers for `particles` (ids are their indices) on a grid of `num_cells` cells,
    /// with the sorted copy in `layout`.
    pub fn new(
        device: &wgpu::Device,
        params: &GpuParams,
        particles: &[InitialParticle],
        num_cells: u32,
        layout: SortedLayout,
    ) -> Self {
        use wgpu::BufferUsages as U;
        let n = particles.len() as u32;
        let init: Vec<GpuParticle> = particles
            .iter()
            .enumerate()
            .map(|(i, q)| GpuParticle::new(q.pos, q.vel, i as u32))
            .collect();
        let storage = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: U::STORAGE | U::COPY_SRC | U::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let split = match layout {
            SortedLayout::Split => n.max(1) as u64,
            SortedLayout::Whole => 1,
        };
        let words = |label: &str, count: u32| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 4 * count.max(1) as u64,
                usage: U::STORAGE | U::COPY_SRC | U::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Self {
            params: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sph.params"),
                contents: &params.to_bytes(),
                usage: U::UNIFORM | U::COPY_DST,
            }),
            particles: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sph.particles"),
                contents: bytemuck::cast_slice(&init),
                usage: U::STORAGE | U::VERTEX | U::COPY_SRC | U::COPY_DST,
            }),
            sorted_pos: storage("sph.sorted_pos", split * SORTED_VEC4_BYTES),
            sorted_vel: storage("sph.sorted_vel", split * SORTED_VEC4_BYTES),
            sorted_whole: (layout == SortedLayout::Whole).then(|| {
                storage(
                    "sph.sorted_whole",
                    n as u64 * std::mem::size_of::<GpuParticle>() as u64,
                )
            }),
            hashes: words("sph.hashes", n),
            slot: words("sph.cell_slot", n),
            bucket: words("sph.cell_bucket", n),
            order: words("sph.sort_order", n),
            neighbours: words("sph.neighbours", n),
            counts: words("sph.cell_counts", num_cells),
            cell_start: words("sph.cell_start", num_cells),
            cell_end: words("sph.cell_end", num_cells),
            positions: words("sph.positions_by_id", 3 * n),
        }
    }
}
