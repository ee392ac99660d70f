//! Reading a scene's state back: particles (by id or raw), positions alone, the index buffers,
//! the diagnostics; the blocking calls poll the device and take their async twin's result.

use super::Simulation;
use crate::error::GpuError;
use crate::layout::{GpuDiagnostics, GpuParticle};
use crate::passes::GpuStage;
use crate::readback::{poll, read_buffer, PendingRead};
use glam::{DVec3, Vec3};
use sph_core::diagnostics::Diagnostics;
use sph_core::reference::ParticleSnapshot;
use std::future::Future;
use std::sync::atomic::Ordering;

/// The per-particle and per-cell `u32` buffers, for tests and tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndexBuffer {
    /// Cell hash of each slot of the state buffer (written by [`crate::Stage::Hash`]).
    Hashes,
    /// Particles per cell.
    Counts,
    /// First sorted slot of each cell.
    CellStart,
    /// One past the last sorted slot of each cell.
    CellEnd,
    /// State-buffer slot of the particle at each sorted position.
    Order,
    /// Neighbour count of each sorted slot (self excluded).
    Neighbours,
}

/// The two particle buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParticleBuffer {
    /// The state between steps ([`Simulation::particle_buffer`]).
    State,
    /// The reordered copy that density reads and writes and forces reads. Read and written
    /// as [`GpuParticle`]s: where the copy is split (the weakly compressible solver), it holds
    /// no acceleration and no pressure (reads give 0; writes drop them; its readers take the
    /// pressure from the density) — see [`GpuParticle::from_sorted`].
    Sorted,
}

impl Simulation {
    /// The state buffer: the particles in cell-sorted order as [`GpuParticle`]s (48 bytes,
    /// position at offset 0), usable as `STORAGE` and as a `VERTEX` (instance) buffer. The
    /// same buffer for the whole run.
    pub fn particle_buffer(&self) -> &wgpu::Buffer {
        &self.buffers.particles
    }

    /// One of the `u32` buffers (for tests and tools).
    pub fn index_buffer(&self, which: IndexBuffer) -> &wgpu::Buffer {
        let b = &self.buffers;
        match which {
            IndexBuffer::Hashes => &b.hashes,
            IndexBuffer::Counts => &b.counts,
            IndexBuffer::CellStart => &b.cell_start,
            IndexBuffer::CellEnd => &b.cell_end,
            IndexBuffer::Order => &b.order,
            IndexBuffer::Neighbours => &b.neighbours,
        }
    }

    /// Reads one of the `u32` buffers back.
    pub fn read_index(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        which: IndexBuffer,
    ) -> Result<Vec<u32>, GpuError> {
        let len = self.index_len(which);
        read_buffer(
            device,
            queue,
            self.index_buffer(which),
            0,
            len,
            "an index buffer",
        )
    }

    /// Reads a particle buffer back in its storage order.
    pub fn read_raw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        which: ParticleBuffer,
    ) -> Result<Vec<GpuParticle>, GpuError> {
        self.prime_now(device, queue);
        let n = self.sizes.len as usize;
        let b = &self.buffers;
        if which == ParticleBuffer::Sorted && b.sorted_whole.is_none() {
            let pos: Vec<[f32; 4]> = read_buffer(device, queue, &b.sorted_pos, 0, n, "particles")?;
            let vel: Vec<[f32; 4]> = read_buffer(device, queue, &b.sorted_vel, 0, n, "particles")?;
            return Ok(pos
                .into_iter()
                .zip(vel)
                .map(|(p, v)| GpuParticle::from_sorted(p, v))
                .collect());
        }
        read_buffer(device, queue, self.particles_of(which), 0, n, "particles")
    }

    /// Overwrites the state buffer with `particles` (storage order; exactly
    /// [`Simulation::len`] of them) and skips the first evaluation: the caller gives the whole
    /// state. For tests that feed a stage arbitrary input.
    pub fn write_raw(&self, queue: &wgpu::Queue, particles: &[GpuParticle]) {
        self.primed.store(true, Ordering::SeqCst);
        self.write_particles(queue, ParticleBuffer::State, particles);
    }

    /// Overwrites a particle buffer with `particles` (exactly [`Simulation::len`] of them),
    /// e.g. with a CPU twin's output between two GPU stages. Writing the state buffer before
    /// the first evaluation was recorded does not skip it (see [`Simulation::write_raw`]).
    pub fn write_particles(
        &self,
        queue: &wgpu::Queue,
        which: ParticleBuffer,
        particles: &[GpuParticle],
    ) {
        assert_eq!(
            particles.len(),
            self.sizes.len as usize,
            "a particle buffer holds one particle per slot"
        );
        let b = &self.buffers;
        if which == ParticleBuffer::Sorted && b.sorted_whole.is_none() {
            let (pos, vel): (Vec<[f32; 4]>, Vec<[f32; 4]>) =
                particles.iter().map(GpuParticle::to_sorted).unzip();
            queue.write_buffer(&b.sorted_pos, 0, bytemuck::cast_slice(&pos));
            queue.write_buffer(&b.sorted_vel, 0, bytemuck::cast_slice(&vel));
            return;
        }
        queue.write_buffer(self.particles_of(which), 0, bytemuck::cast_slice(particles));
    }

    /// The buffer of whole particles `which` names (the sorted copy only in DFSPH's layout).
    fn particles_of(&self, which: ParticleBuffer) -> &wgpu::Buffer {
        match which {
            ParticleBuffer::State => &self.buffers.particles,
            ParticleBuffer::Sorted => self.buffers.whole(),
        }
    }

    /// Overwrites one of the `u32` buffers with `values` (its whole length), e.g. with a CPU
    /// twin's output between two GPU stages.
    pub fn write_index(&self, queue: &wgpu::Queue, which: IndexBuffer, values: &[u32]) {
        assert_eq!(values.len(), self.index_len(which), "length of {which:?}");
        queue.write_buffer(self.index_buffer(which), 0, bytemuck::cast_slice(values));
    }

    /// Values in one of the `u32` buffers.
    fn index_len(&self, which: IndexBuffer) -> usize {
        match which {
            IndexBuffer::Counts | IndexBuffer::CellStart | IndexBuffer::CellEnd => {
                self.sizes.num_cells as usize
            }
            _ => self.sizes.len as usize,
        }
    }

    pub(crate) fn prime_now(&self, device: &wgpu::Device, queue: &wgpu::Queue) {
        if self.primed.load(Ordering::SeqCst) {
            return;
        }
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("sph.prime"),
        });
        self.prime(&mut enc);
        queue.submit([enc.finish()]);
    }

    /// The particles ordered by id at the current time: positions x^n, velocities
    /// v^n = v^{n−½} + ½ a^n Δt, densities, pressures, neighbour counts; the same as
    /// `CpuSolver::snapshot`. Copies back the state buffer and the neighbour counts (52
    /// bytes a particle); [`Simulation::read_positions`] copies 12.
    pub fn read_particles(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<ParticleSnapshot, GpuError> {
        let read = self.read_particles_async(device, queue);
        poll(device, "particles")?;
        pollster::block_on(read)
    }

    /// [`Simulation::read_particles`] without blocking: the copy is submitted now, and the
    /// future resolves once wgpu's map callback has run. On native backends that happens in
    /// `device.poll`, so poll the device while awaiting (e.g. `device.poll(wgpu::PollType::Poll)`
    /// in a frame loop); in a browser the runtime does. The future borrows nothing.
    pub fn read_particles_async(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> impl Future<Output = Result<ParticleSnapshot, GpuError>> + wgpu::WasmNotSend + 'static
    {
        let mut enc = self.encoder(device, "sph.read_particles");
        self.prime(&mut enc);
        let parts = self.particle_parts();
        let state = parts[0].2;
        let read = PendingRead::submit(device, queue, enc, &parts, "particles");
        let half = 0.5 * self.derived.dt;
        async move {
            read.read(|bytes| {
                let (raw, neighbours) = bytes.split_at(state as usize);
                snapshot(raw, neighbours, half)
            })
            .await?
        }
    }

    /// The positions x^n ordered by id, as in [`Simulation::read_particles`], from a small
    /// compute pass that packs them by id on the GPU: 12 bytes a particle cross to the CPU
    /// (`read_particles` copies 52). Ids the state cannot hold are left out there (see
    /// `shaders/positions.wgsl`); [`Simulation::read_particles`] refuses them.
    pub fn read_positions(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Vec<Vec3>, GpuError> {
        let read = self.read_positions_async(device, queue);
        poll(device, "positions")?;
        pollster::block_on(read)
    }

    /// [`Simulation::read_positions`] without blocking (see
    /// [`Simulation::read_particles_async`] for who must poll the device).
    pub fn read_positions_async(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> impl Future<Output = Result<Vec<Vec3>, GpuError>> + wgpu::WasmNotSend + 'static {
        let mut enc = self.encoder(device, "sph.read_positions");
        self.prime(&mut enc);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.positions"),
                timestamp_writes: None,
            });
            self.positions.record(&self.pipelines.positions, &mut pass);
        }
        let read = PendingRead::submit(device, queue, enc, &self.position_parts(), "positions");
        read.read(bytemuck::pod_collect_to_vec::<u8, Vec3>)
    }

    /// Bytes that [`Simulation::read_positions`] and [`Simulation::read_particles`] copy back
    /// (the sums of the copies they submit).
    pub fn readback_bytes(&self) -> (u64, u64) {
        let sum = |parts: &[(&wgpu::Buffer, u64, u64)]| parts.iter().map(|p| p.2).sum();
        (sum(&self.position_parts()), sum(&self.particle_parts()))
    }

    /// The copies of `read_particles`: the state buffer, then the neighbour counts.
    fn particle_parts(&self) -> [(&wgpu::Buffer, u64, u64); 2] {
        let n = self.sizes.len as u64;
        [
            (&self.buffers.particles, 0, n * PARTICLE_BYTES as u64),
            (&self.buffers.neighbours, 0, 4 * n),
        ]
    }

    /// The copy of `read_positions`: the packed positions the positions pass wrote.
    fn position_parts(&self) -> [(&wgpu::Buffer, u64, u64); 1] {
        [(&self.buffers.positions, 0, 12 * self.sizes.len as u64)]
    }

    fn encoder(&self, device: &wgpu::Device, label: &str) -> wgpu::CommandEncoder {
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
    }

    /// Records the diagnostics reduction into `encoder`; its result (80 bytes) is then read by
    /// [`Simulation::read_recorded_diagnostics`].
    pub fn record_diagnostics(&self, encoder: &mut wgpu::CommandEncoder) {
        self.prime(encoder);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sph.diagnostics"),
            timestamp_writes: None,
        });
        let diagnostics = &self.diagnostics;
        diagnostics.record(&self.pipelines.diagnostics, &mut pass);
    }

    /// Reads the result of the last recorded (and submitted) diagnostics reduction.
    pub fn read_recorded_diagnostics(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<GpuDiagnostics, GpuError> {
        let v: Vec<GpuDiagnostics> =
            read_buffer(device, queue, &self.diagnostics.total, 0, 1, "diagnostics")?;
        Ok(v[0])
    }

    /// Runs the diagnostics reduction on the GPU and reads its 80 bytes back.
    pub fn gpu_diagnostics(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<GpuDiagnostics, GpuError> {
        let read = self.gpu_diagnostics_async(device, queue);
        poll(device, "diagnostics")?;
        pollster::block_on(read)
    }

    /// [`Simulation::gpu_diagnostics`] without blocking (see
    /// [`Simulation::read_particles_async`] for who must poll the device).
    pub fn gpu_diagnostics_async(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> impl Future<Output = Result<GpuDiagnostics, GpuError>> + wgpu::WasmNotSend + 'static {
        let mut enc = self.encoder(device, "sph.diagnostics");
        self.record_diagnostics(&mut enc);
        let record = std::mem::size_of::<GpuDiagnostics>() as u64;
        let parts = [(&self.diagnostics.total, 0, record)];
        let read = PendingRead::submit(device, queue, enc, &parts, "diagnostics");
        read.read(bytemuck::pod_read_unaligned::<GpuDiagnostics>)
    }

    /// [`Simulation::gpu_diagnostics`] as sph-core's [`Diagnostics`] (sums taken in f32 on
    /// the GPU), so that `check_guards` applies.
    pub fn diagnostics(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Diagnostics, GpuError> {
        let read = self.diagnostics_async(device, queue);
        poll(device, "diagnostics")?;
        pollster::block_on(read)
    }

    /// [`Simulation::diagnostics`] without blocking (see
    /// [`Simulation::read_particles_async`] for who must poll the device).
    pub fn diagnostics_async(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> impl Future<Output = Result<Diagnostics, GpuError>> + wgpu::WasmNotSend + 'static {
        let read = self.gpu_diagnostics_async(device, queue);
        let n = self.sizes.len as usize;
        async move { Ok(to_diagnostics(&read.await?, n)) }
    }
}

/// Bytes of one [`GpuParticle`].
const PARTICLE_BYTES: usize = std::mem::size_of::<GpuParticle>();

/// The snapshot by id of the state buffer's bytes and the neighbour counts' (both in storage
/// order), with v^n = v^{n−½} + ½ a^n Δt.
fn snapshot(raw: &[u8], neighbours: &[u8], half_dt: f32) -> Result<ParticleSnapshot, GpuError> {
    let n = raw.len() / PARTICLE_BYTES;
    let mut s = ParticleSnapshot::zeroed(n);
    let particles = raw.chunks_exact(PARTICLE_BYTES);
    for (q, k) in particles.zip(neighbours.chunks_exact(4)) {
        let q: GpuParticle = bytemuck::pod_read_unaligned(q);
        let i = q.id as usize;
        if i >= n {
            return Err(GpuError::Readback {
                what: "particles",
                message: format!(
                    "particle id {i} is not below the count {n}: the state is corrupt"
                ),
            });
        }
        let v = glam::Vec3A::from(q.vel) + glam::Vec3A::from(q.acc) * half_dt;
        s.pos[i] = Vec3::from(q.pos);
        s.vel[i] = v.into();
        s.density[i] = q.density;
        s.pressure[i] = q.pressure;
        s.neighbours[i] = bytemuck::pod_read_unaligned(k);
    }
    Ok(s)
}

/// sph-core's measures from the GPU reduction.
pub fn to_diagnostics(g: &GpuDiagnostics, particles: usize) -> Diagnostics {
    let v3 = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let any = g.finite > 0;
    Diagnostics {
        particles,
        kinetic_energy: g.kinetic as f64,
        potential_energy: g.potential as f64,
        internal_energy: g.internal as f64,
        momentum: v3(g.momentum),
        momentum_scale: g.momentum_scale as f64,
        angular_momentum: v3(g.angular),
        v_max: g.v_max,
        density_min: if any { g.density_min } else { f32::INFINITY },
        density_mean: (g.density_sum as f64 / g.finite.max(1) as f64) as f32,
        density_max: if any {
            g.density_max
        } else {
            f32::NEG_INFINITY
        },
        outside_box: g.outside_box as usize,
        on_wall: g.on_wall as usize,
        non_finite: g.non_finite as usize,
    }
}
