//! Per-scene GPU state and the recording of a step: a sequencer over the stages of
//! `src/passes/` ([`Stage`]).
//!
//! One step records, as the CPU reference runs them ([`sph_core::reference`]), the stages of
//! [`Stage::STEP`]: integrate → hash (+ histogram) → scan → scatter → reorder → ranges →
//! density → forces. The state buffer ([`Simulation::particle_buffer`]) holds the particles in
//! cell-sorted order between steps, like the CPU solver's storage order. A scene with mesh
//! obstacles adds the [`BoundaryStage`]s where `CpuSolver::step` calls their twins (placement
//! of moving bodies and keep-out after integrate, the boundary's densities after density, its
//! forces after forces; `simulation/boundary.rs`); a scene without records the fluid's alone.

mod boundary;
mod buffers;
mod limits;
mod readout;
mod timer;

pub(crate) use boundary::BoundaryBuffers;
pub(crate) use buffers::{Buffers, SortedLayout};
pub(crate) use limits::Dispatches;
pub use readout::{to_diagnostics, IndexBuffer, ParticleBuffer};
pub use timer::GpuStageTimes;

use crate::error::GpuError;
use crate::layout::GpuParams;
use crate::passes::{
    Bind, BoundaryBind, BoundaryBindings, Diagnostics, GpuStage, Positions, StageBindings,
};
pub use crate::passes::{BoundaryStage, Stage};
use crate::pipelines::Pipelines;
use boundary::GpuBoundary;
use sph_core::grid::Grid;
use sph_core::reference::{Boundary, Constants};
use sph_core::scene::{InitialParticle, Scene, SceneGeometry};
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
    /// The mesh obstacles' boundary particles and stages; `None` without obstacles (then no
    /// boundary stage is recorded: the step is the fluid's alone, as before).
    boundary: Option<GpuBoundary>,
}

/// One dispatch group of a step: a fluid stage or a boundary stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Item {
    Fluid(Stage),
    Boundary(BoundaryStage),
}

impl Item {
    fn name(self) -> &'static str {
        match self {
            Item::Fluid(s) => s.name(),
            Item::Boundary(s) => s.name(),
        }
    }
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
    /// The GPU state of a scene: its particles, sorted and evaluated at the first step, and its
    /// mesh obstacles' boundary particles (as the CPU reference makes them). A device below
    /// the pipelines' limits gets [`GpuError::LimitTooLow`], a scene too large for its buffer
    /// or dispatch limits [`GpuError::TooLarge`], both naming the limit; obstacles the GPU
    /// cannot run (more than [`crate::layout::MAX_GPU_BODIES`])
    /// [`GpuError::ObstaclesUnsupported`].
    pub fn new(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        scene: &Scene,
    ) -> Result<Self, GpuError> {
        scene
            .params
            .check_solver(Solver::Wcsph, "the GPU simulation")?;
        if scene.obstacles.is_empty() {
            let particles = scene.particles()?;
            let derived = scene.derive(&particles)?;
            return Self::with_derived(device, pipelines, scene.params, derived, &particles);
        }
        let geometry = scene.geometry()?;
        let particles = scene.particles_in(&geometry)?;
        let derived = scene.derive(&particles)?;
        Self::with_geometry(
            device,
            pipelines,
            scene.params,
            derived,
            &particles,
            &geometry,
            &scene.name,
        )
    }

    /// The GPU state of given particles among the obstacles of `geometry` (from
    /// `Scene::geometry`), as `CpuSolver::with_geometry` makes them; `name` is the scene's,
    /// for messages.
    #[allow(clippy::too_many_arguments)]
    pub fn with_geometry(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        params: SimParams,
        derived: Derived,
        particles: &[InitialParticle],
        geometry: &SceneGeometry,
        name: &str,
    ) -> Result<Self, GpuError> {
        let mut sim = Self::with_derived(device, pipelines, params, derived, particles)?;
        if geometry.no_obstacles() {
            return Ok(sim);
        }
        let c = Constants::new(&params, derived.mass);
        let limit = params.max_particles as usize;
        let boundary =
            Boundary::new(&c, &sim.grid, geometry, params.spacing, limit).map_err(|e| {
                sph_core::ParamError::TooManyParticles {
                    count: e.count as u64,
                    max: e.limit as u64,
                }
            })?;
        let (host, triangles) = boundary::host_of(&c, params.spacing, geometry, &boundary, name)?;
        let buffers = BoundaryBuffers::new(
            device,
            &sim.gpu_params,
            &boundary,
            &host,
            &triangles,
            &sim.sizes,
            &sim.grid,
        )?;
        let bind = BoundaryBind {
            device,
            fluid: &sim.buffers,
            sizes: &sim.sizes,
            boundary: &buffers,
        };
        let bindings = BoundaryBindings::bind(&bind, &pipelines.boundary, &pipelines.stages)?;
        sim.boundary = Some(GpuBoundary {
            device: device.clone(),
            buffers,
            bindings,
            host,
        });
        Ok(sim)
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

    /// Checks the scene against the device, makes its buffers (the sorted copy split, as the
    /// weakly compressible stages read it) and binds every stage to them.
    pub(crate) fn with_derived(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        params: SimParams,
        derived: Derived,
        particles: &[InitialParticle],
    ) -> Result<Self, GpuError> {
        Self::with_layout(
            device,
            pipelines,
            params,
            derived,
            particles,
            SortedLayout::Split,
        )
    }

    /// [`Simulation::with_derived`] with the sorted copy in `layout` (DFSPH's is whole).
    pub(crate) fn with_layout(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        params: SimParams,
        derived: Derived,
        particles: &[InitialParticle],
        layout: SortedLayout,
    ) -> Result<Self, GpuError> {
        Pipelines::check(device)?;
        let n = params.check_count(particles.len())?;
        let grid = Grid::for_particles(params.box_min, params.box_max, params.h, n as usize);
        let sizes = Dispatches::check(&device.limits(), &grid, n)?;
        let gpu_params = GpuParams::new(&params, &derived, &grid, n);
        let buffers = Buffers::new(device, &gpu_params, particles, sizes.num_cells, layout);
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
            boundary: None,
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
        self.timer = Timer::new(device, queue, max_substeps, self.step_items().len() as u32);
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
        if let Some(b) = &mut self.boundary {
            let fluid = (&self.buffers, &self.sizes);
            b.write_poses(
                encoder,
                fluid,
                &self.pipelines,
                self.steps,
                substeps,
                self.derived.dt,
            );
        }
        let items = self.step_items();
        let mut timed: Vec<&'static str> = Vec::new();
        let mut done = 0;
        if let Some(t) = &self.timer {
            let timed_steps = t.timed_steps(substeps);
            for _ in 0..timed_steps {
                for &item in &items {
                    let ts = Some((&t.set, 2 * timed.len() as u32));
                    timed.push(item.name());
                    self.record_item_timed(encoder, item, self.slot(done), ts);
                }
                done += 1;
            }
        }
        if done < substeps {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sph.steps"),
                timestamp_writes: None,
            });
            for k in done..substeps {
                match &self.boundary {
                    // Exactly the fluid's stages, as before boundaries existed.
                    None => {
                        for stage in Stage::STEP {
                            self.stages.record(&self.pipelines.stages, stage, &mut pass);
                        }
                    }
                    Some(_) => {
                        for &item in &items {
                            self.record_item(item, self.slot(k), &mut pass);
                        }
                    }
                }
            }
        }
        if let Some(t) = &self.timer {
            t.finish(encoder, timed);
        }
        self.steps += substeps as u64;
    }

    /// The names of the stages a step records, in order (the fluid's [`Stage::STEP`], and with
    /// obstacles the [`BoundaryStage`]s among them): what [`GpuStageTimes`] names.
    pub fn stage_names(&self) -> Vec<&'static str> {
        self.step_items().into_iter().map(Item::name).collect()
    }

    /// The uniform slot of substep `k` of a recorded step: its own for moving bodies, the
    /// one slot of a static scene.
    fn slot(&self, k: u32) -> u32 {
        match &self.boundary {
            Some(b) if b.host.is_moving() => k,
            _ => 0,
        }
    }

    /// The dispatch groups of one step, in order: [`Stage::STEP`], and with obstacles the
    /// boundary stages where the CPU reference runs their twins (`CpuSolver::step`): the
    /// moving bodies placed and the keep-out after the drift, the boundary's densities after
    /// the fluid's, its forces after the fluid's.
    fn step_items(&self) -> Vec<Item> {
        let Some(b) = &self.boundary else {
            return Stage::STEP.map(Item::Fluid).to_vec();
        };
        let mut out = Vec::new();
        for stage in Stage::STEP {
            if stage == Stage::Hash {
                if b.host.is_moving() {
                    out.push(Item::Boundary(BoundaryStage::Place));
                }
                out.push(Item::Boundary(BoundaryStage::KeepOut));
            }
            out.push(Item::Fluid(stage));
            match stage {
                Stage::Density => out.extend([
                    Item::Boundary(BoundaryStage::Density),
                    Item::Boundary(BoundaryStage::ParticleDensity),
                ]),
                Stage::Forces => out.extend([
                    Item::Boundary(BoundaryStage::Forces),
                    Item::Boundary(BoundaryStage::Reaction),
                ]),
                _ => {}
            }
        }
        out
    }

    fn record_item(&self, item: Item, slot: u32, pass: &mut wgpu::ComputePass<'_>) {
        match (item, &self.boundary) {
            (Item::Fluid(stage), _) => self.stages.record(&self.pipelines.stages, stage, pass),
            (Item::Boundary(stage), Some(b)) => b.bindings.record(
                &self.pipelines.boundary,
                &self.pipelines.stages,
                stage,
                slot,
                pass,
            ),
            (Item::Boundary(_), None) => {}
        }
    }

    fn record_item_timed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        item: Item,
        slot: u32,
        ts: Option<(&wgpu::QuerySet, u32)>,
    ) {
        let label = format!("sph.{}", item.name());
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(&label),
            timestamp_writes: ts.map(|(set, k)| wgpu::ComputePassTimestampWrites {
                query_set: set,
                beginning_of_pass_write_index: Some(k),
                end_of_pass_write_index: Some(k + 1),
            }),
        });
        self.record_item(item, slot, &mut pass);
    }

    /// Records the first evaluation if it has not been: sort, density, forces at the initial
    /// positions (with the boundary's terms), then v^{−½} = v⁰ − ½ a⁰ Δt (as `CpuSolver::new`).
    fn prime(&self, encoder: &mut wgpu::CommandEncoder) {
        if self.primed.swap(true, Ordering::SeqCst) {
            return;
        }
        for item in self.step_items() {
            match item {
                Item::Fluid(Stage::Integrate)
                | Item::Boundary(BoundaryStage::Place | BoundaryStage::KeepOut) => {}
                _ => self.record_item_timed(encoder, item, 0, None),
            }
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sph.start"),
            timestamp_writes: None,
        });
        let integrate = &self.pipelines.stages.integrate;
        self.stages.integrate.record_start(integrate, &mut pass);
    }

    /// Records one boundary stage alone (for tests; nothing without obstacles), reading
    /// uniform slot 0 (the start's poses, or the first substep's of the last step).
    pub fn record_boundary_stage(&self, encoder: &mut wgpu::CommandEncoder, stage: BoundaryStage) {
        if self.boundary.is_some() {
            self.record_item_timed(encoder, Item::Boundary(stage), 0, None);
        }
    }

    /// Marks the first evaluation as recorded: for a solver (DFSPH) that runs the stages its
    /// own way and must never get the leapfrog's start.
    pub(crate) fn mark_primed(&self) {
        self.primed.store(true, Ordering::SeqCst);
    }

    /// Records the sort of a step (hash, scan, scatter, reorder, ranges) into an open pass:
    /// the state buffer's particles gathered into the sorted copy.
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
        self.record_item_timed(encoder, Item::Fluid(stage), 0, None);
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
        self.buffers.bytes()
            + self.stages.scan.0.scratch_bytes()
            + self.diagnostics.bytes()
            + self.boundary.as_ref().map_or(0, |b| b.buffers.bytes())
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
