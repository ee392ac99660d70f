//! Per-scene GPU state and the recording of a step.
//!
//! One step records, as the CPU reference runs them ([`sph_core::reference`]), eight stages,
//! each its own compute pass (so each can be timed and tested alone):
//! integrate → hash (+ histogram) → scan → scatter → reorder → ranges → density → forces.
//! The state buffer ([`Simulation::particle_buffer`]) holds the particles in cell-sorted order
//! between steps, like the CPU solver's storage order.

use crate::error::GpuError;
use crate::layout::{GpuDiagnostics, GpuLen, GpuParams, GpuParticle};
use crate::pipelines::{dispatch, split_groups, Pipelines, WORKGROUP};
use crate::readback::{map_and_read, read_buffer};
use crate::scan::{entry, PrefixScan};
use glam::{DVec3, Vec3};
use sph_core::diagnostics::Diagnostics;
use sph_core::grid::Grid;
use sph_core::reference::ParticleSnapshot;
use sph_core::scene::{InitialParticle, Scene};
use sph_core::{Derived, ParamError, SimParams};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use wgpu::util::DeviceExt;

/// One compute pass of a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Leapfrog kick and drift, walls (`integrate.wgsl`).
    Integrate,
    /// Cell hash and per-cell counts (`hash.wgsl`).
    Hash,
    /// Exclusive prefix sum of the counts: each cell's first slot (`scan.wgsl`).
    Scan,
    /// Stable counting-sort scatter: the sorted order (`scatter.wgsl`).
    Scatter,
    /// Particles gathered into sorted order (`reorder.wgsl`).
    Reorder,
    /// Cell ends (`ranges.wgsl`).
    Ranges,
    /// Density, pressure, neighbour counts (`density.wgsl`).
    Density,
    /// Accelerations; writes the sorted particles back to the state buffer (`forces.wgsl`).
    Forces,
}

impl Stage {
    /// The stages of one step, in order.
    pub const STEP: [Stage; 8] = [
        Stage::Integrate,
        Stage::Hash,
        Stage::Scan,
        Stage::Scatter,
        Stage::Reorder,
        Stage::Ranges,
        Stage::Density,
        Stage::Forces,
    ];

    /// Lower-case name (as in timings and labels).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Integrate => "integrate",
            Stage::Hash => "hash",
            Stage::Scan => "scan",
            Stage::Scatter => "scatter",
            Stage::Reorder => "reorder",
            Stage::Ranges => "ranges",
            Stage::Density => "density",
            Stage::Forces => "forces",
        }
    }
}

/// The per-particle and per-cell `u32` buffers, for tests and tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndexBuffer {
    /// Cell hash of each slot of the state buffer (written by [`Stage::Hash`]).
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
    /// The reordered copy that density reads and writes and forces reads.
    Sorted,
}

/// GPU time per stage, from timestamp queries.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTimes {
    /// (stage name, milliseconds per step), in step order.
    pub per_step_ms: Vec<(&'static str, f64)>,
    /// Steps the times are averaged over.
    pub steps: u32,
}

impl PassTimes {
    /// Sum over the stages \[ms per step\].
    pub fn total_ms(&self) -> f64 {
        self.per_step_ms.iter().map(|(_, t)| t).sum()
    }
}

struct Timer {
    set: wgpu::QuerySet,
    capacity: u32,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
    /// The stage of each query pair written by the last `step`.
    last: Mutex<Option<Vec<Stage>>>,
}

struct Buffers {
    params: wgpu::Buffer,
    particles: wgpu::Buffer,
    sorted: wgpu::Buffer,
    hashes: wgpu::Buffer,
    slot: wgpu::Buffer,
    bucket: wgpu::Buffer,
    order: wgpu::Buffer,
    neighbours: wgpu::Buffer,
    counts: wgpu::Buffer,
    cell_start: wgpu::Buffer,
    cell_end: wgpu::Buffer,
    diag_records: wgpu::Buffer,
    diag_total: wgpu::Buffer,
}

struct BindGroups {
    clear_counts: wgpu::BindGroup,
    hash: wgpu::BindGroup,
    fill_buckets: wgpu::BindGroup,
    rank: wgpu::BindGroup,
    reorder: wgpu::BindGroup,
    ranges: wgpu::BindGroup,
    density: wgpu::BindGroup,
    forces: wgpu::BindGroup,
    integrate: wgpu::BindGroup,
    start: wgpu::BindGroup,
    diag_partials: wgpu::BindGroup,
    diag_finish: wgpu::BindGroup,
}

/// One scene's particles and neighbour grid on the GPU.
pub struct Simulation {
    params: SimParams,
    derived: Derived,
    grid: Grid,
    gpu_params: GpuParams,
    n: u32,
    num_cells: u32,
    pipelines: Pipelines,
    buffers: Buffers,
    bind: BindGroups,
    scan: PrefixScan,
    particle_groups: [u32; 3],
    cell_groups: [u32; 3],
    diag_groups: [u32; 3],
    /// Whether the first evaluation (sort, density, forces, v^{−½}) has been recorded.
    primed: AtomicBool,
    steps: u64,
    timer: Option<Timer>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("particles", &self.n)
            .field("cells", &self.num_cells)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

fn check_binding(limits: &wgpu::Limits, what: &str, bytes: u64) -> Result<(), GpuError> {
    for (limit, name) in [
        (
            limits.max_storage_buffer_binding_size,
            "max_storage_buffer_binding_size",
        ),
        (limits.max_buffer_size, "max_buffer_size"),
    ] {
        if bytes > limit {
            return Err(GpuError::TooLarge {
                what: what.to_owned(),
                needed: bytes,
                limit,
                limit_name: name,
            });
        }
    }
    Ok(())
}

fn groups_for(limits: &wgpu::Limits, what: &str, items: u32) -> Result<[u32; 3], GpuError> {
    let max = limits.max_compute_workgroups_per_dimension;
    let groups = items.div_ceil(WORKGROUP);
    split_groups(groups, max).ok_or_else(|| GpuError::TooLarge {
        what: format!("{what} ({items} invocations)"),
        needed: groups as u64,
        limit: max as u64 * max as u64,
        limit_name: "max_compute_workgroups_per_dimension²",
    })
}

impl Simulation {
    /// The GPU state of a scene: its particles, sorted and evaluated at the first step.
    pub fn new(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        scene: &Scene,
    ) -> Result<Self, GpuError> {
        let particles = scene.particles()?;
        let derived = scene.derive(&particles)?;
        Self::with_derived(device, pipelines, scene.params, derived, &particles)
    }

    /// The GPU state of given particles (checked as `CpuSolver::from_particles` checks them).
    pub fn from_particles(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        params: SimParams,
        particles: &[InitialParticle],
    ) -> Result<Self, GpuError> {
        params.check_count(particles.len())?;
        let v0 = particles.iter().map(|q| q.vel.length()).fold(0.0, f32::max);
        let derived = params.derive(v0)?;
        for (index, q) in particles.iter().enumerate() {
            if !(q.pos.cmpge(params.box_min).all() && q.pos.cmple(params.box_max).all()) {
                return Err(ParamError::ParticleOutsideBox {
                    index,
                    pos: q.pos,
                    min: params.box_min,
                    max: params.box_max,
                }
                .into());
            }
        }
        Self::with_derived(device, pipelines, params, derived, particles)
    }

    fn with_derived(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        params: SimParams,
        derived: Derived,
        particles: &[InitialParticle],
    ) -> Result<Self, GpuError> {
        let n = params.check_count(particles.len())?;
        let grid = Grid::new(params.box_min, params.box_max, params.h);
        let cells = grid.num_cells();
        if cells > u32::MAX as usize / 2 {
            return Err(GpuError::TooLarge {
                what: format!("a grid of {cells} cells"),
                needed: cells as u64,
                limit: u32::MAX as u64 / 2,
                limit_name: "u32 cell hash",
            });
        }
        let num_cells = cells as u32;
        let limits = device.limits();
        let particle_bytes = n as u64 * std::mem::size_of::<GpuParticle>() as u64;
        check_binding(&limits, &format!("{n} particles"), particle_bytes)?;
        check_binding(
            &limits,
            &format!("a grid of {num_cells} cells"),
            4 * cells as u64,
        )?;
        let particle_groups = groups_for(&limits, "a particle pass", n)?;
        let cell_groups = groups_for(&limits, "a cell pass", num_cells)?;
        let diag_groups = groups_for(&limits, "the diagnostics", n)?;
        let diag_count = n.div_ceil(WORKGROUP);

        let gpu_params = GpuParams::new(&params, &derived, &grid, n);
        let init: Vec<GpuParticle> = particles
            .iter()
            .enumerate()
            .map(|(i, q)| GpuParticle::new(q.pos, q.vel, i as u32))
            .collect();
        use wgpu::BufferUsages as U;
        let words = |label: &str, count: u32| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 4 * count.max(1) as u64,
                usage: U::STORAGE | U::COPY_SRC | U::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let buffers = Buffers {
            params: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sph.params"),
                contents: bytemuck::bytes_of(&gpu_params),
                usage: U::UNIFORM | U::COPY_DST,
            }),
            particles: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sph.particles"),
                contents: bytemuck::cast_slice(&init),
                usage: U::STORAGE | U::VERTEX | U::COPY_SRC | U::COPY_DST,
            }),
            sorted: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.particles_sorted"),
                size: particle_bytes,
                usage: U::STORAGE | U::COPY_SRC | U::COPY_DST,
                mapped_at_creation: false,
            }),
            hashes: words("sph.hashes", n),
            slot: words("sph.cell_slot", n),
            bucket: words("sph.cell_bucket", n),
            order: words("sph.sort_order", n),
            neighbours: words("sph.neighbours", n),
            counts: words("sph.cell_counts", num_cells),
            cell_start: words("sph.cell_start", num_cells),
            cell_end: words("sph.cell_end", num_cells),
            diag_records: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.diagnostics.records"),
                size: diag_count as u64 * std::mem::size_of::<GpuDiagnostics>() as u64,
                usage: U::STORAGE,
                mapped_at_creation: false,
            }),
            diag_total: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.diagnostics.total"),
                size: std::mem::size_of::<GpuDiagnostics>() as u64,
                usage: U::STORAGE | U::COPY_SRC,
                mapped_at_creation: false,
            }),
        };
        let diag_len = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sph.diagnostics.len"),
            contents: bytemuck::bytes_of(&GpuLen {
                len: diag_count,
                _pad: [0; 3],
            }),
            usage: U::UNIFORM,
        });
        let b = &buffers;
        let group = |label: &str, p: &wgpu::ComputePipeline, e: &[(u32, &wgpu::Buffer)]| {
            let entries: Vec<_> = e.iter().map(|&(i, buf)| entry(i, buf)).collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &p.get_bind_group_layout(0),
                entries: &entries,
            })
        };
        let bind = BindGroups {
            clear_counts: group(
                "sph.bind.clear_counts",
                &pipelines.clear_counts,
                &[(0, &b.params), (3, &b.counts)],
            ),
            hash: group(
                "sph.bind.hash",
                &pipelines.hash_count,
                &[
                    (0, &b.params),
                    (1, &b.particles),
                    (2, &b.hashes),
                    (3, &b.counts),
                    (4, &b.slot),
                ],
            ),
            fill_buckets: group(
                "sph.bind.fill_buckets",
                &pipelines.fill_buckets,
                &[
                    (0, &b.params),
                    (1, &b.hashes),
                    (2, &b.slot),
                    (3, &b.cell_start),
                    (5, &b.bucket),
                ],
            ),
            rank: group(
                "sph.bind.rank",
                &pipelines.rank,
                &[
                    (0, &b.params),
                    (1, &b.hashes),
                    (3, &b.cell_start),
                    (4, &b.counts),
                    (5, &b.bucket),
                    (6, &b.order),
                ],
            ),
            reorder: group(
                "sph.bind.reorder",
                &pipelines.reorder,
                &[
                    (0, &b.params),
                    (1, &b.order),
                    (2, &b.particles),
                    (3, &b.sorted),
                ],
            ),
            ranges: group(
                "sph.bind.ranges",
                &pipelines.ranges,
                &[
                    (0, &b.params),
                    (1, &b.cell_start),
                    (2, &b.counts),
                    (3, &b.cell_end),
                ],
            ),
            density: group(
                "sph.bind.density",
                &pipelines.density,
                &[
                    (0, &b.params),
                    (1, &b.sorted),
                    (2, &b.cell_start),
                    (3, &b.cell_end),
                    (4, &b.neighbours),
                ],
            ),
            forces: group(
                "sph.bind.forces",
                &pipelines.forces,
                &[
                    (0, &b.params),
                    (1, &b.sorted),
                    (2, &b.cell_start),
                    (3, &b.cell_end),
                    (4, &b.particles),
                ],
            ),
            integrate: group(
                "sph.bind.integrate",
                &pipelines.integrate,
                &[(0, &b.params), (1, &b.particles)],
            ),
            start: group(
                "sph.bind.start",
                &pipelines.start,
                &[(0, &b.params), (1, &b.particles)],
            ),
            diag_partials: group(
                "sph.bind.diagnostics.partials",
                &pipelines.diag_partials,
                &[(0, &b.params), (1, &b.particles), (2, &b.diag_records)],
            ),
            diag_finish: group(
                "sph.bind.diagnostics.finish",
                &pipelines.diag_finish,
                &[(3, &diag_len), (4, &b.diag_records), (5, &b.diag_total)],
            ),
        };
        let scan = PrefixScan::new(
            device,
            pipelines,
            &buffers.counts,
            &buffers.cell_start,
            num_cells,
        )?;
        Ok(Self {
            params,
            derived,
            grid,
            gpu_params,
            n,
            num_cells,
            pipelines: pipelines.clone(),
            buffers,
            bind,
            scan,
            particle_groups,
            cell_groups,
            diag_groups,
            primed: AtomicBool::new(false),
            steps: 0,
            timer: None,
        })
    }

    /// Turns on per-stage GPU timing for steps of up to `max_substeps` substeps (the stages of
    /// further substeps run untimed). Returns false, and times nothing, when the device lacks
    /// `TIMESTAMP_QUERY`.
    pub fn enable_timestamps(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        max_substeps: u32,
    ) -> bool {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return false;
        }
        let per_step = 2 * Stage::STEP.len() as u32;
        let capacity =
            (per_step * max_substeps.max(1)).min(wgpu::QUERY_SET_MAX_QUERIES / per_step * per_step);
        let bytes = capacity as u64 * 8;
        self.timer = Some(Timer {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("sph.timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: capacity,
            }),
            capacity,
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.timestamps.resolve"),
                size: bytes,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.timestamps.readback"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period() as f64,
            last: Mutex::new(None),
        });
        true
    }

    /// GPU time per stage of the last [`Simulation::step`], averaged over its substeps; `None`
    /// when timing is off or no step was recorded since it was turned on. Call after the step's
    /// commands were submitted.
    pub fn read_pass_times(&self, device: &wgpu::Device) -> Result<Option<PassTimes>, GpuError> {
        let Some(t) = &self.timer else {
            return Ok(None);
        };
        let Some(stages) = t.last.lock().unwrap().take() else {
            return Ok(None);
        };
        let raw: Vec<u64> = map_and_read(device, &t.readback, t.readback.size(), "timestamps")?;
        let mut ms = Stage::STEP.map(|s| (s.name(), 0.0f64));
        for (k, stage) in stages.iter().enumerate() {
            let (a, b) = (raw[2 * k], raw[2 * k + 1]);
            let dt = b.saturating_sub(a) as f64 * t.period_ns * 1e-6;
            let i = Stage::STEP.iter().position(|s| s == stage).unwrap();
            ms[i].1 += dt;
        }
        let timed_steps = (stages.len() / Stage::STEP.len()).max(1) as u32;
        Ok(Some(PassTimes {
            per_step_ms: ms
                .iter()
                .map(|&(n, t)| (n, t / timed_steps as f64))
                .collect(),
            steps: timed_steps,
        }))
    }

    /// Records `substeps` time steps into `encoder` (nothing is submitted). The first call
    /// also records the initial sort and evaluation. Timed steps (see
    /// [`Simulation::enable_timestamps`]) give each stage a compute pass of its own, between
    /// two timestamps; untimed ones are recorded together in one compute pass, which spares
    /// the per-pass cost (wgpu's pass setup and validation, the driver's pass boundaries) that
    /// dominates small scenes. Both run the same dispatches, so the results are the same.
    pub fn step(&mut self, encoder: &mut wgpu::CommandEncoder, substeps: u32) {
        self.prime(encoder);
        let mut timed: Vec<Stage> = Vec::new();
        let mut untimed = substeps;
        if let Some(t) = &self.timer {
            let per_step = Stage::STEP.len() as u32;
            let timed_steps = (t.capacity / (2 * per_step)).min(substeps);
            for _ in 0..timed_steps {
                for stage in Stage::STEP {
                    let ts = Some((&t.set, 2 * timed.len() as u32));
                    timed.push(stage);
                    self.record_stage_timed(encoder, stage, ts);
                }
            }
            untimed -= timed_steps;
        }
        if untimed > 0 {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.steps"),
                timestamp_writes: None,
            });
            for _ in 0..untimed {
                for stage in Stage::STEP {
                    self.record_stage_in(&mut pass, stage);
                }
            }
        }
        if let Some(t) = &self.timer {
            if !timed.is_empty() {
                let count = 2 * timed.len() as u32;
                encoder.resolve_query_set(&t.set, 0..count, &t.resolve, 0);
                encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, count as u64 * 8);
                *t.last.lock().unwrap() = Some(timed);
            }
        }
        self.steps += substeps as u64;
    }

    /// Stops per-stage timing: later steps are recorded in one compute pass each call.
    pub fn disable_timestamps(&mut self) {
        self.timer = None;
    }

    /// Records the first evaluation if it has not been: sort, density, forces at the initial
    /// positions, then v^{−½} = v⁰ − ½ a⁰ Δt (as `CpuSolver::new`).
    fn prime(&self, encoder: &mut wgpu::CommandEncoder) {
        if self.primed.swap(true, Ordering::SeqCst) {
            return;
        }
        for stage in &Stage::STEP[1..] {
            self.record_stage(encoder, *stage);
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sph.start"),
            timestamp_writes: None,
        });
        dispatch(
            &mut pass,
            &self.pipelines.start,
            &self.bind.start,
            self.particle_groups,
        );
    }

    /// Records one stage alone (for tests and tools; [`Simulation::step`] records them all).
    pub fn record_stage(&self, encoder: &mut wgpu::CommandEncoder, stage: Stage) {
        self.record_stage_timed(encoder, stage, None);
    }

    fn record_stage_timed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        stage: Stage,
        ts: Option<(&wgpu::QuerySet, u32)>,
    ) {
        let label = format!("sph.{}", stage.name());
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(&label),
            timestamp_writes: ts.map(|(set, k)| wgpu::ComputePassTimestampWrites {
                query_set: set,
                beginning_of_pass_write_index: Some(k),
                end_of_pass_write_index: Some(k + 1),
            }),
        });
        self.record_stage_in(&mut pass, stage);
    }

    /// The dispatches of one stage, into an open compute pass.
    fn record_stage_in(&self, pass: &mut wgpu::ComputePass<'_>, stage: Stage) {
        let (p, b, g) = (&self.pipelines, &self.bind, self.particle_groups);
        match stage {
            Stage::Integrate => dispatch(pass, &p.integrate, &b.integrate, g),
            Stage::Hash => {
                dispatch(pass, &p.clear_counts, &b.clear_counts, self.cell_groups);
                dispatch(pass, &p.hash_count, &b.hash, g);
            }
            Stage::Scan => self.scan.record(p, pass),
            Stage::Scatter => {
                dispatch(pass, &p.fill_buckets, &b.fill_buckets, g);
                dispatch(pass, &p.rank, &b.rank, g);
            }
            Stage::Reorder => dispatch(pass, &p.reorder, &b.reorder, g),
            Stage::Ranges => dispatch(pass, &p.ranges, &b.ranges, self.cell_groups),
            Stage::Density => dispatch(pass, &p.density, &b.density, g),
            Stage::Forces => dispatch(pass, &p.forces, &b.forces, g),
        }
    }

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
        let len = match which {
            IndexBuffer::Counts | IndexBuffer::CellStart | IndexBuffer::CellEnd => self.num_cells,
            _ => self.n,
        };
        read_buffer(
            device,
            queue,
            self.index_buffer(which),
            0,
            len as usize,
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
        let buf = match which {
            ParticleBuffer::State => &self.buffers.particles,
            ParticleBuffer::Sorted => &self.buffers.sorted,
        };
        read_buffer(device, queue, buf, 0, self.n as usize, "particles")
    }

    /// Overwrites the state buffer with `particles` (storage order; exactly
    /// [`Simulation::len`] of them) and skips the first evaluation: the caller gives the whole
    /// state. For tests that feed a stage arbitrary input.
    pub fn write_raw(&self, queue: &wgpu::Queue, particles: &[GpuParticle]) {
        assert_eq!(
            particles.len(),
            self.n as usize,
            "write_raw needs one particle per slot"
        );
        self.primed.store(true, Ordering::SeqCst);
        queue.write_buffer(&self.buffers.particles, 0, bytemuck::cast_slice(particles));
    }

    fn prime_now(&self, device: &wgpu::Device, queue: &wgpu::Queue) {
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
    /// `CpuSolver::snapshot`.
    pub fn read_particles(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<ParticleSnapshot, GpuError> {
        let raw = self.read_raw(device, queue, ParticleBuffer::State)?;
        let nb = self.read_index(device, queue, IndexBuffer::Neighbours)?;
        let n = raw.len();
        let half = 0.5 * self.derived.dt;
        let mut s = ParticleSnapshot {
            pos: vec![Vec3::ZERO; n],
            vel: vec![Vec3::ZERO; n],
            density: vec![0.0; n],
            pressure: vec![0.0; n],
            neighbours: vec![0; n],
        };
        for (q, &k) in raw.iter().zip(&nb) {
            let i = q.id as usize;
            if i >= n {
                return Err(GpuError::Readback {
                    what: "particles",
                    message: format!(
                        "particle id {i} is not below the count {n}: the state is corrupt"
                    ),
                });
            }
            let v = glam::Vec3A::from(q.vel) + glam::Vec3A::from(q.acc) * half;
            s.pos[i] = Vec3::from(q.pos);
            s.vel[i] = v.into();
            s.density[i] = q.density;
            s.pressure[i] = q.pressure;
            s.neighbours[i] = k;
        }
        Ok(s)
    }

    /// Records the diagnostics reduction into `encoder`; its result (80 bytes) is then read by
    /// [`Simulation::read_recorded_diagnostics`].
    pub fn record_diagnostics(&self, encoder: &mut wgpu::CommandEncoder) {
        self.prime(encoder);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sph.diagnostics"),
            timestamp_writes: None,
        });
        let p = &self.pipelines;
        dispatch(
            &mut pass,
            &p.diag_partials,
            &self.bind.diag_partials,
            self.diag_groups,
        );
        dispatch(&mut pass, &p.diag_finish, &self.bind.diag_finish, [1, 1, 1]);
    }

    /// Reads the result of the last recorded (and submitted) diagnostics reduction.
    pub fn read_recorded_diagnostics(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<GpuDiagnostics, GpuError> {
        let v: Vec<GpuDiagnostics> =
            read_buffer(device, queue, &self.buffers.diag_total, 0, 1, "diagnostics")?;
        Ok(v[0])
    }

    /// Runs the diagnostics reduction on the GPU and reads its 80 bytes back.
    pub fn gpu_diagnostics(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<GpuDiagnostics, GpuError> {
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("sph.diagnostics"),
        });
        self.record_diagnostics(&mut enc);
        queue.submit([enc.finish()]);
        self.read_recorded_diagnostics(device, queue)
    }

    /// [`Simulation::gpu_diagnostics`] as sph-core's [`Diagnostics`] (sums taken in f32 on
    /// the GPU), so that `check_guards` applies.
    pub fn diagnostics(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Diagnostics, GpuError> {
        let g = self.gpu_diagnostics(device, queue)?;
        Ok(to_diagnostics(&g, self.n as usize))
    }

    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// The derived values (mass, Δt, …).
    pub fn derived(&self) -> &Derived {
        &self.derived
    }
    /// The neighbour grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// The uniform block the passes read.
    pub fn gpu_params(&self) -> &GpuParams {
        &self.gpu_params
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.n as usize
    }
    /// Always false: a simulation holds at least one particle.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// Number of grid cells.
    pub fn num_cells(&self) -> usize {
        self.num_cells as usize
    }
    /// Levels of the prefix scan over the cells.
    pub fn scan_levels(&self) -> usize {
        self.scan.levels()
    }
    /// Steps recorded.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Simulated time of the recorded steps \[s\].
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.derived.dt as f64
    }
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
