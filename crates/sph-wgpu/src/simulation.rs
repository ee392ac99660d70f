//! Per-scene GPU state and the recording of a step: a sequencer over the stages of
//! `src/passes/` ([`Stage`]).
//!
//! One step records, as the CPU reference runs them ([`sph_core::reference`]), the stages of
//! [`Stage::STEP`]: integrate → hash (+ histogram) → scan → scatter → reorder → ranges →
//! density → forces. The state buffer ([`Simulation::particle_buffer`]) holds the particles in
//! cell-sorted order between steps, like the CPU solver's storage order.

mod buffers;
mod limits;
mod readout;
mod timer;

pub(crate) use buffers::Buffers;
pub(crate) use limits::Dispatches;
pub use readout::{to_diagnostics, IndexBuffer, ParticleBuffer};
pub use timer::GpuStageTimes;

use crate::error::GpuError;
use crate::layout::GpuParams;
pub use crate::passes::Stage;
use crate::passes::{Bind, Diagnostics, GpuStage, Positions, StageBindings};
use crate::pipelines::Pipelines;
use sph_core::grid::Grid;
use sph_core::scene::{InitialParticle, Scene};
use sph_core::{Derived, SimParams, Solver};
use std::sync::atomic::{AtomicBool, Ordering};
use timer::Timer;

/// One scene's particles and neighbour grid on the GPU.
pub struct Simulation {
    params: SimParams,
    derived: Derived,
    grid: Grid,
    gpu_params: GpuParams,
    pub(crate) sizes: Dispatches,
    pipelines: Pipelines,
    pub(crate) buffers: Buffers,
    stages: StageBindings,
    diagnostics: Diagnostics,
    positions: Positions,
    /// Whether the first evaluation (sort, density, forces, v^{−½}) has been recorded.
    primed: AtomicBool,
    steps: u64,
    timer: Option<Timer>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("particles", &self.sizes.len)
            .field("cells", &self.sizes.num_cells)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// The GPU state of a scene: its particles, sorted and evaluated at the first step. A
    /// device below the pipelines' limits gets [`GpuError::LimitTooLow`], a scene too large
    /// for its buffer or dispatch limits [`GpuError::TooLarge`], both naming the limit; a
    /// scene with mesh obstacles [`GpuError::ObstaclesUnsupported`] (CPU only, so far).
    pub fn new(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        scene: &Scene,
    ) -> Result<Self, GpuError> {
        scene
            .params
            .check_solver(Solver::Wcsph, "the GPU simulation")?;
        if !scene.obstacles.is_empty() {
            return Err(GpuError::ObstaclesUnsupported {
                scene: scene.name.clone(),
                count: scene.obstacles.len(),
            });
        }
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
        params.check_solver(Solver::Wcsph, "the GPU simulation")?;
        let derived = params.derive_for(particles)?;
        Self::with_derived(device, pipelines, params, derived, particles)
    }

    /// Checks the scene against the device, makes its buffers and binds every stage to them.
    pub(crate) fn with_derived(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        params: SimParams,
        derived: Derived,
        particles: &[InitialParticle],
    ) -> Result<Self, GpuError> {
        Pipelines::check(device)?;
        let n = params.check_count(particles.len())?;
        let grid = Grid::for_particles(params.box_min, params.box_max, params.h, n as usize);
        let sizes = Dispatches::check(&device.limits(), &grid, n)?;
        let gpu_params = GpuParams::new(&params, &derived, &grid, n);
        let buffers = Buffers::new(device, &gpu_params, particles, sizes.num_cells);
        let scene = Bind {
            device,
            buffers: &buffers,
            sizes: &sizes,
        };
        let stages = StageBindings::bind(&scene, &pipelines.stages)?;
        let diagnostics = Diagnostics::bind(&scene, &pipelines.diagnostics)?;
        let positions = Positions::bind(&scene, &pipelines.positions)?;
        Ok(Self {
            params,
            derived,
            grid,
            gpu_params,
            sizes,
            pipelines: pipelines.clone(),
            buffers,
            stages,
            diagnostics,
            positions,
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
        self.timer = Timer::new(device, queue, max_substeps);
        self.timer.is_some()
    }

    /// Stops per-stage timing: later steps are recorded in one compute pass each call.
    pub fn disable_timestamps(&mut self) {
        self.timer = None;
    }

    /// GPU time per stage of the last [`Simulation::step`], averaged over its substeps; `None`
    /// when timing is off or no step was recorded since it was turned on. Call after the step's
    /// commands were submitted.
    pub fn read_pass_times(
        &self,
        device: &wgpu::Device,
    ) -> Result<Option<GpuStageTimes>, GpuError> {
        match &self.timer {
            Some(t) => t.read(device),
            None => Ok(None),
        }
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
            let timed_steps = t.timed_steps(substeps);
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
                    self.stages.record(&self.pipelines.stages, stage, &mut pass);
                }
            }
        }
        if let Some(t) = &self.timer {
            t.finish(encoder, timed);
        }
        self.steps += substeps as u64;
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
        let integrate = &self.pipelines.stages.integrate;
        self.stages.integrate.record_start(integrate, &mut pass);
    }

    /// Marks the first evaluation as recorded: for a solver (DFSPH) that runs the stages its
    /// own way and must never get the leapfrog's start.
    pub(crate) fn mark_primed(&self) {
        self.primed.store(true, Ordering::SeqCst);
    }

    /// Records the sort of a step (hash, scan, scatter, reorder, ranges) into an open pass:
    /// the state buffer's particles gathered into the sorted buffer.
    pub(crate) fn record_sort(&self, pass: &mut wgpu::ComputePass<'_>) {
        for stage in [
            Stage::Hash,
            Stage::Scan,
            Stage::Scatter,
            Stage::Reorder,
            Stage::Ranges,
        ] {
            self.stages.record(&self.pipelines.stages, stage, pass);
        }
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
        self.stages.record(&self.pipelines.stages, stage, &mut pass);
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
        self.sizes.len as usize
    }
    /// Always false: a simulation holds at least one particle.
    pub fn is_empty(&self) -> bool {
        self.sizes.len == 0
    }
    /// Number of grid cells.
    pub fn num_cells(&self) -> usize {
        self.sizes.num_cells as usize
    }
    /// Levels of the prefix scan over the cells.
    pub fn scan_levels(&self) -> usize {
        self.stages.scan.0.levels()
    }
    /// Bytes of every GPU buffer this scene holds (particles, sort, cells, scan scratch,
    /// diagnostics, the positions' read-back), not counting the pipelines, which every scene
    /// on the device shares.
    pub fn gpu_bytes(&self) -> u64 {
        self.buffers.bytes() + self.stages.scan.0.scratch_bytes() + self.diagnostics.bytes()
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
