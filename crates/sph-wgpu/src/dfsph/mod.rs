//! The divergence-free solver (DFSPH) on the GPU: the stages of
//! `sph_core::reference::DfsphSolver`, each a WGSL pass (`shaders/dfsph_*.wgsl`) that rounds
//! as its CPU twin does, over the sort the weakly compressible solver records.
//!
//! A step is three submissions: the divergence solve; the non-pressure accelerations, the
//! CFL step and the constant-density solve; then the drift, the sort, the one neighbour
//! search (densities and pairs) and the factors. A solve's iterations need its mean error to
//! know when to stop; instead of reading it back after every iteration, `dfsph_check`
//! decides on the device and sets the control block's `going` flag, which the iterations
//! after convergence read and return on at once. The host records as many iterations as the
//! last step's solve needed, plus one, and reads the control block once per solve (more only
//! when a solve needs more than that, and then again a round at a time).
//!
//! State between steps: the particles in cell order in both particle buffers (the sorted one
//! the passes work on, copied to the state buffer that readers and renderers see), their
//! velocities whole-step (no leapfrog half step), and in each particle's `acc` the solves'
//! warm-start sums and pressure sum (κ of the density solve, of the divergence solve, σ).

mod layout;
mod pipelines;

pub use layout::{GpuDfsphControl, GpuDfsphParams, SOLVE_DENSITY, SOLVE_DIVERGENCE};
pub use pipelines::DfsphPipelines;

use crate::error::GpuError;
use crate::pipelines::{dispatch, Pipelines};
use crate::readback::PendingRead;
use crate::scan::entry;
use crate::simulation::{Simulation, SortedLayout};
use layout::MAX_PAIRS_OFFSET;
use sph_core::grid::Grid;
use sph_core::reference::dfsph::{frame_remaining, time_after};
use sph_core::reference::{self, Constants, DfsphError, DfsphStep, DfsphTotals};
use sph_core::scene::{InitialParticle, Scene};
use sph_core::{Derived, DfsphParams, SimParams, Solver};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Wall-clock time of each part of the steps taken, submission to read-back.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DfsphGpuTimes {
    /// The divergence solves.
    pub divergence: Duration,
    /// Non-pressure accelerations, CFL steps and the constant-density solves.
    pub density: Duration,
    /// Drift, sort, neighbour search and factors.
    pub evaluate: Duration,
    /// Read-backs of the control block.
    pub readbacks: u64,
}

/// The per-scene buffers of DFSPH beside the simulation's.
struct DfsphBuffers {
    uniform: wgpu::Buffer,
    pair_scale: wgpu::Buffer,
    pair_ref: wgpu::Buffer,
    pair_count: wgpu::Buffer,
    control: wgpu::Buffer,
    factor: wgpu::Buffer,
    delta: wgpu::Buffer,
    partials: wgpu::Buffer,
    applied: wgpu::Buffer,
    accel: wgpu::Buffer,
}

struct Bound {
    group: wgpu::BindGroup,
    groups: [u32; 3],
}

/// One DFSPH scene on the GPU.
pub struct DfsphSimulation {
    sim: Simulation,
    pipelines: DfsphPipelines,
    params: SimParams,
    derived: Derived,
    dfsph: DfsphParams,
    uniform: GpuDfsphParams,
    buffers: DfsphBuffers,
    bound: HashMap<&'static str, Bound>,
    time: f64,
    dt: f32,
    /// `dt_max` capped by the stability limits; `uniform.dt_cap` holds the step's limit
    /// below it ([`DfsphParams::next_dt_limit`], as `DfsphSolver`).
    dt_cap: f32,
    primed: bool,
    /// Iterations to record in a solve's first round, per solve.
    budget: [u32; 2],
    /// A fixed round instead (see [`DfsphSimulation::set_round`]).
    round: Option<u32>,
    last: DfsphStep,
    totals: DfsphTotals,
    times: DfsphGpuTimes,
}

impl std::fmt::Debug for DfsphSimulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DfsphSimulation")
            .field("particles", &self.sim.len())
            .field("time", &self.time)
            .field("steps", &self.totals.steps)
            .finish_non_exhaustive()
    }
}

/// Entry points over the particles; the others run one workgroup.
const PARTICLE_PASSES: &[&str] = &[
    "dfsph_pairs",
    "dfsph_factor",
    "rate_divergence",
    "rate_density",
    "kick_warm",
    "kick_density",
    "kick_divergence",
    "warm_divergence",
    "warm_density",
    "clear_divergence",
    "clear_density",
    "dfsph_forces",
    "speed_start",
    "accelerate",
    "drift",
];
const SINGLE_PASSES: &[&str] = &[
    "begin",
    "check_divergence_first",
    "check_divergence",
    "check_density_first",
    "check_density",
    "choose_dt",
];

/// Pair slots a particle starts with: 1.5 times the lattice points within h (real
/// neighbours and ghosts together rarely pass the full sphere's count); a search that finds
/// more grows them.
fn initial_capacity(h: f32, spacing: f32) -> u32 {
    let r = (h / spacing) as f64;
    let sphere = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    ((1.5 * sphere).ceil() as u32).next_multiple_of(8).max(16)
}

impl DfsphSimulation {
    /// The GPU state of a scene whose `params.solver` is `dfsph`, sorted and evaluated at the
    /// first step. Errors as [`Simulation::new`], and [`GpuError::LimitTooLow`] for a device
    /// below the DFSPH passes' needs ([`crate::requirements::dfsph_limits`]).
    pub fn new(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        dfsph: &DfsphPipelines,
        scene: &Scene,
    ) -> Result<Self, GpuError> {
        scene
            .params
            .check_solver(Solver::Dfsph, "the GPU DFSPH simulation")?;
        if !scene.obstacles.is_empty() {
            return Err(GpuError::ObstaclesUnsupported {
                scene: scene.name.clone(),
                count: scene.obstacles.len(),
                why: "the DFSPH solver has no boundary stages (issue 13)".to_owned(),
            });
        }
        let particles = scene.particles()?;
        let derived = scene.derive(&particles)?;
        Self::with_derived(device, pipelines, dfsph, scene.params, derived, &particles)
    }

    /// The GPU state of given particles.
    pub fn from_particles(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        dfsph: &DfsphPipelines,
        params: SimParams,
        particles: &[InitialParticle],
    ) -> Result<Self, GpuError> {
        params.check_solver(Solver::Dfsph, "the GPU DFSPH simulation")?;
        let derived = params.derive_for(particles)?;
        Self::with_derived(device, pipelines, dfsph, params, derived, particles)
    }

    fn with_derived(
        device: &wgpu::Device,
        pipelines: &Pipelines,
        dfsph_pipelines: &DfsphPipelines,
        params: SimParams,
        derived: Derived,
        particles: &[InitialParticle],
    ) -> Result<Self, GpuError> {
        DfsphPipelines::check(device)?;
        // The inner simulation's Δt is 0: its readers and diagnostics then add no half kick
        // (DFSPH's velocities are whole-step) and its own time stays 0.
        let mut flat = derived;
        flat.dt = 0.0;
        // Whole particles in the sorted copy: the solves keep their state in `acc`.
        let sim = Simulation::with_layout(
            device,
            pipelines,
            params,
            flat,
            particles,
            SortedLayout::Whole,
        )?;
        sim.mark_primed();
        let dfsph = params.dfsph;
        let n = sim.len() as u32;
        let constants = Constants::new(&params, derived.mass);
        let partials = sim.sizes.len.div_ceil(crate::pipelines::WORKGROUP);
        let uniform = GpuDfsphParams {
            capacity: initial_capacity(params.h, params.spacing),
            num_partials: partials,
            min_neighbours: reference::surface_threshold(params.h, params.spacing),
            divergence: dfsph.divergence as u32,
            min_iterations: dfsph.min_iterations,
            max_iterations: dfsph.max_iterations,
            divergence_tolerance: dfsph.divergence_tolerance,
            density_tolerance: dfsph.density_tolerance,
            divergence_warm_start: dfsph.divergence_warm_start,
            density_warm_start: dfsph.density_warm_start,
            cfl: dfsph.cfl,
            dt_cap: reference::dt_cap(&dfsph, &derived),
            dt_min: dfsph.dt_min,
            remaining: 0.0,
            tiny: reference::dfsph_factor::tiny(&constants),
            start: 1,
        };
        check_pairs(device, n, uniform.capacity)?;
        let buffers = DfsphBuffers::new(device, &uniform, n, partials);
        let mut s = Self {
            sim,
            pipelines: dfsph_pipelines.clone(),
            params,
            derived,
            dfsph,
            uniform,
            buffers,
            bound: HashMap::new(),
            time: 0.0,
            dt: 0.0,
            dt_cap: uniform.dt_cap,
            primed: false,
            budget: [2, dfsph.min_iterations.max(1) + 1],
            round: None,
            last: DfsphStep::default(),
            totals: DfsphTotals {
                dt_min: f32::INFINITY,
                ..Default::default()
            },
            times: DfsphGpuTimes::default(),
        };
        s.bind(device);
        Ok(s)
    }

    /// The buffer of each binding number the DFSPH shaders use.
    fn binding(&self, k: u32) -> &wgpu::Buffer {
        let (s, d) = (&self.sim.buffers, &self.buffers);
        match k {
            0 => &s.params,
            1 => s.whole(),
            2 => &s.cell_start,
            4 => &s.neighbours,
            5 => &d.uniform,
            6 => &d.pair_scale,
            7 => &d.pair_ref,
            8 => &d.pair_count,
            9 => &d.control,
            10 => &d.factor,
            11 => &d.delta,
            12 => &d.partials,
            13 => &d.applied,
            14 => &d.accel,
            15 => &s.particles,
            _ => panic!("binding {k} of a DFSPH shader has no buffer"),
        }
    }

    /// Binds every entry point to this scene's buffers.
    fn bind(&mut self, device: &wgpu::Device) {
        let particles = self.sim.sizes.particles;
        let mut bound = HashMap::new();
        for (names, groups) in [(PARTICLE_PASSES, particles), (SINGLE_PASSES, [1, 1, 1])] {
            for &name in names {
                let e = self.pipelines.entry(name);
                let entries: Vec<_> = e
                    .bindings
                    .iter()
                    .map(|&k| entry(k, self.binding(k)))
                    .collect();
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&format!("sph.bind.{name}")),
                    layout: &e.pipeline.get_bind_group_layout(0),
                    entries: &entries,
                });
                bound.insert(name, Bound { group, groups });
            }
        }
        self.bound = bound;
    }

    fn rec(&self, pass: &mut wgpu::ComputePass<'_>, name: &'static str) {
        let b = &self.bound[name];
        dispatch(
            pass,
            &self.pipelines.entry(name).pipeline,
            &b.group,
            b.groups,
        );
    }

    fn pass<'e>(encoder: &'e mut wgpu::CommandEncoder, label: &str) -> wgpu::ComputePass<'e> {
        encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(label),
            timestamp_writes: None,
        })
    }

    fn encoder(device: &wgpu::Device, label: &str) -> wgpu::CommandEncoder {
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
    }

    /// Submits `encoder` with a copy of the control block and reads it.
    fn read_control(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: wgpu::CommandEncoder,
    ) -> Result<GpuDfsphControl, GpuError> {
        self.times.readbacks += 1;
        let bytes = std::mem::size_of::<GpuDfsphControl>() as u64;
        let parts = [(&self.buffers.control, 0, bytes)];
        PendingRead::submit(device, queue, encoder, &parts, "DFSPH control")
            .wait(device, bytemuck::pod_read_unaligned::<GpuDfsphControl>)
    }

    /// Records the search and the factors at the sorted positions, then the copy of the
    /// sorted particles to the state buffer.
    fn record_evaluate(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.clear_buffer(&self.buffers.control, MAX_PAIRS_OFFSET, Some(4));
        {
            let mut pass = Self::pass(encoder, "sph.dfsph.evaluate");
            self.rec(&mut pass, "dfsph_pairs");
            self.rec(&mut pass, "dfsph_factor");
        }
        let s = &self.sim.buffers;
        let sorted = s.whole();
        encoder.copy_buffer_to_buffer(sorted, 0, &s.particles, 0, sorted.size());
    }

    /// After a search: grows the pair slots when a particle had more pairs than they hold,
    /// and searches again (the search and the factors depend only on the positions).
    fn fit_pairs(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        c: GpuDfsphControl,
    ) -> Result<GpuDfsphControl, GpuError> {
        if c.max_pairs <= self.uniform.capacity {
            return Ok(c);
        }
        self.resize_pairs(
            device,
            queue,
            (c.max_pairs + c.max_pairs / 4).next_multiple_of(8),
        )?;
        let mut enc = Self::encoder(device, "sph.dfsph.regrow");
        self.record_evaluate(&mut enc);
        let c = self.read_control(device, queue, enc)?;
        debug_assert!(c.max_pairs <= self.uniform.capacity);
        Ok(c)
    }

    fn resize_pairs(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        capacity: u32,
    ) -> Result<(), GpuError> {
        let n = self.sim.len() as u32;
        check_pairs(device, n, capacity)?;
        self.uniform.capacity = capacity;
        self.buffers.pair_scale = pair_buffer(device, "sph.dfsph.pair_scale", n, capacity, 4);
        self.buffers.pair_ref = pair_buffer(device, "sph.dfsph.pair_ref", n, capacity, 4);
        queue.write_buffer(&self.buffers.uniform, 0, &self.uniform.to_bytes());
        self.bind(device);
        Ok(())
    }

    /// Sets the pair slots per particle (the default, 1.5 times the lattice points within
    /// h, suits most scenes; fewer save memory). A search that finds more pairs than the
    /// slots hold grows them, so any value gives the same steps. After the first evaluation
    /// the search runs again into the new slots.
    pub fn set_pair_capacity(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        capacity: u32,
    ) -> Result<(), GpuError> {
        self.resize_pairs(device, queue, capacity.max(1))?;
        if self.primed {
            let mut enc = Self::encoder(device, "sph.dfsph.resize");
            self.record_evaluate(&mut enc);
            let c = self.read_control(device, queue, enc)?;
            self.fit_pairs(device, queue, c)?;
        }
        Ok(())
    }

    /// The first evaluation (sort, search, factors) and the first step's CFL Δt from
    /// |v + g Δt_cap|, as `DfsphSolver::new`.
    fn prime(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<(), GpuError> {
        if self.primed {
            return Ok(());
        }
        self.primed = true;
        self.uniform.start = 1;
        queue.write_buffer(&self.buffers.uniform, 0, &self.uniform.to_bytes());
        let mut enc = Self::encoder(device, "sph.dfsph.prime");
        {
            let mut pass = Self::pass(&mut enc, "sph.dfsph.sort");
            self.sim.record_sort(&mut pass);
        }
        self.record_evaluate(&mut enc);
        {
            let mut pass = Self::pass(&mut enc, "sph.dfsph.first_dt");
            self.rec(&mut pass, "speed_start");
            self.rec(&mut pass, "choose_dt");
        }
        let c = self.read_control(device, queue, enc)?;
        let c = self.fit_pairs(device, queue, c)?;
        self.dt = c.dt;
        self.uniform.start = 0;
        Ok(())
    }

    fn names(solve: u32) -> [&'static str; 6] {
        if solve == SOLVE_DIVERGENCE {
            [
                "rate_divergence",
                "warm_divergence",
                "clear_divergence",
                "check_divergence_first",
                "kick_divergence",
                "check_divergence",
            ]
        } else {
            [
                "rate_density",
                "warm_density",
                "clear_density",
                "check_density_first",
                "kick_density",
                "check_density",
            ]
        }
    }

    fn record_iterations(&self, pass: &mut wgpu::ComputePass<'_>, solve: u32, k: u32) {
        let [rate, _, _, _, kick, check] = Self::names(solve);
        for _ in 0..k {
            self.rec(pass, kick);
            self.rec(pass, rate);
            self.rec(pass, check);
        }
    }

    /// Records a solve after what `encoder` holds (its warm start, its first error and the
    /// first round of iterations), then rounds of iterations until the control block says
    /// it stopped. Returns the control block after it.
    fn run_solve(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut enc: wgpu::CommandEncoder,
        solve: u32,
    ) -> Result<GpuDfsphControl, GpuError> {
        let [rate, warm, clear, first, _, _] = Self::names(solve);
        let fraction = if solve == SOLVE_DIVERGENCE {
            self.dfsph.divergence_warm_start
        } else {
            self.dfsph.density_warm_start
        };
        let max = self.dfsph.max_iterations;
        let round = self.round.unwrap_or(self.budget[solve as usize]).min(max);
        {
            let mut pass = Self::pass(&mut enc, "sph.dfsph.solve");
            self.rec(&mut pass, "begin");
            if fraction != 0.0 {
                self.rec(&mut pass, rate);
                self.rec(&mut pass, warm);
                self.rec(&mut pass, "kick_warm");
            } else {
                self.rec(&mut pass, clear);
            }
            self.rec(&mut pass, rate);
            self.rec(&mut pass, first);
            self.record_iterations(&mut pass, solve, round);
        }
        let mut c = self.read_control(device, queue, enc)?;
        while c.going != 0 && c.iterations < max {
            let k = round.max(1).min(max - c.iterations);
            let mut enc = Self::encoder(device, "sph.dfsph.solve_more");
            {
                let mut pass = Self::pass(&mut enc, "sph.dfsph.solve_more");
                self.record_iterations(&mut pass, solve, k);
            }
            c = self.read_control(device, queue, enc)?;
        }
        self.budget[solve as usize] = c.iterations + 1;
        Ok(c)
    }

    /// Advances one step of the CFL-adaptive Δt (submitted and finished when it returns:
    /// a step needs its solves' read-backs, so it records into its own encoders).
    pub fn step(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<DfsphStep, GpuError> {
        self.step_bounded(device, queue, None)
    }

    /// One step that ends at `end` \[s\] when the CFL step reaches it
    /// (`sph_core::reference::frame_dt`, as `DfsphSolver::step_toward`).
    pub fn step_toward(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        end: f64,
    ) -> Result<DfsphStep, GpuError> {
        self.step_bounded(device, queue, Some(end))
    }

    /// Steps until the simulated time is `t` \[s\], the last step ending exactly there.
    pub fn run_until(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        t: f64,
    ) -> Result<(), GpuError> {
        while self.time < t {
            self.step_toward(device, queue, t)?;
        }
        Ok(())
    }

    fn step_bounded(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        end: Option<f64>,
    ) -> Result<DfsphStep, GpuError> {
        self.prime(device, queue)?;
        let remaining = frame_remaining(end, self.time);
        self.uniform.remaining = remaining.unwrap_or(0.0);
        queue.write_buffer(&self.buffers.uniform, 0, &self.uniform.to_bytes());
        let mut report = DfsphStep::default();
        let t = Instant::now();
        if self.dfsph.divergence {
            let enc = Self::encoder(device, "sph.dfsph.divergence");
            let c = self.run_solve(device, queue, enc, SOLVE_DIVERGENCE)?;
            report.divergence_iterations = c.divergence_iterations;
            report.divergence_error = c.divergence_error;
            self.totals.divergence_unconverged +=
                u64::from(c.divergence_error > self.dfsph.divergence_tolerance);
        }
        let t = lap(t, &mut self.times.divergence);
        let mut enc = Self::encoder(device, "sph.dfsph.density");
        {
            let mut pass = Self::pass(&mut enc, "sph.dfsph.forces");
            self.rec(&mut pass, "dfsph_forces");
            self.rec(&mut pass, "choose_dt");
            self.rec(&mut pass, "accelerate");
        }
        let c = self.run_solve(device, queue, enc, SOLVE_DENSITY)?;
        if c.diverged != 0 {
            return Err(GpuError::Dfsph(DfsphError::Diverged {
                step: self.totals.steps,
                time: self.time,
                v_max: c.v_max,
                dt: c.cfl_dt,
                dt_min: self.dfsph.dt_min,
            }));
        }
        let dt = c.dt;
        report.dt = dt;
        report.density_iterations = c.density_iterations;
        report.density_error = c.density_error;
        self.totals.density_unconverged +=
            u64::from(c.density_error > self.dfsph.density_tolerance);
        // The next step's limit, written with the next step's uniform block.
        self.uniform.dt_cap =
            self.dfsph
                .next_dt_limit(self.uniform.dt_cap, c.density_iterations, self.dt_cap);
        let t = lap(t, &mut self.times.density);
        let mut enc = Self::encoder(device, "sph.dfsph.evaluate");
        {
            let mut pass = Self::pass(&mut enc, "sph.dfsph.drift_sort");
            self.rec(&mut pass, "drift");
            self.sim.record_sort(&mut pass);
        }
        self.record_evaluate(&mut enc);
        let c = self.read_control(device, queue, enc)?;
        self.fit_pairs(device, queue, c)?;
        lap(t, &mut self.times.evaluate);
        self.dt = dt;
        self.time = time_after(self.time, dt, end, remaining);
        self.totals.add(&report);
        self.last = report;
        Ok(report)
    }

    /// The weakly compressible machinery this solver shares: its buffers' readers
    /// (`read_particles`, `read_positions`, `diagnostics`, `particle_buffer`). Its own
    /// `time()` and `derived().dt` are 0; this solver's are [`DfsphSimulation::time`] and
    /// [`DfsphSimulation::dt`].
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }
    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// The derived values (mass, limits, the weakly compressible Δt).
    pub fn derived(&self) -> &Derived {
        &self.derived
    }
    /// The neighbour grid (the weakly compressible simulation's, which sorts the particles).
    pub fn grid(&self) -> &Grid {
        self.sim.grid()
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.sim.len()
    }
    /// Always false: a simulation holds at least one particle.
    pub fn is_empty(&self) -> bool {
        self.sim.is_empty()
    }
    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The Δt of the last step (before the first: of the first) \[s\]; 0 before the first
    /// evaluation was recorded.
    pub fn dt(&self) -> f32 {
        self.dt
    }
    /// The largest Δt a step may take \[s\] (`dt_max` capped by the viscous and force limits).
    pub fn dt_cap(&self) -> f32 {
        self.dt_cap
    }

    /// The next step's Δt limit \[s\]: [`Self::dt_cap`] unless recent density solves needed
    /// more than `target_iterations` ([`DfsphParams::next_dt_limit`]).
    pub fn dt_limit(&self) -> f32 {
        self.uniform.dt_cap
    }
    /// What the last step did.
    pub fn last_step(&self) -> DfsphStep {
        self.last
    }
    /// Totals over the steps taken.
    pub fn totals(&self) -> &DfsphTotals {
        &self.totals
    }
    /// Wall-clock time per part of the steps.
    pub fn times(&self) -> &DfsphGpuTimes {
        &self.times
    }
    /// Iterations a solve records between two read-backs of the control block: `None` (the
    /// default) for the last step's count plus one, `Some(1)` for a read-back after every
    /// iteration (what the device-side check spares; for measuring it), `Some(k)` for k.
    /// The results are the same whatever the round.
    pub fn set_round(&mut self, round: Option<u32>) {
        self.round = round.map(|k| k.max(1));
    }
    /// Bytes of every GPU buffer this scene holds: [`Simulation::gpu_bytes`] and DFSPH's own
    /// (the pair slots most of all).
    pub fn gpu_bytes(&self) -> u64 {
        let d = &self.buffers;
        self.sim.gpu_bytes()
            + [
                &d.uniform,
                &d.pair_scale,
                &d.pair_ref,
                &d.pair_count,
                &d.control,
                &d.factor,
                &d.delta,
                &d.partials,
                &d.applied,
                &d.accel,
            ]
            .iter()
            .map(|b| b.size())
            .sum::<u64>()
    }
    /// Pair slots per particle now (they grow when a search finds more).
    pub fn pair_capacity(&self) -> u32 {
        self.uniform.capacity
    }
    /// Records the first evaluation if it has not been (submitted at once).
    pub fn evaluate(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<(), GpuError> {
        self.prime(device, queue)
    }
    /// The per-particle DFSPH buffers, for tests and tools.
    pub fn buffer(&self, which: DfsphBuffer) -> &wgpu::Buffer {
        let d = &self.buffers;
        match which {
            DfsphBuffer::PairScale => &d.pair_scale,
            DfsphBuffer::PairRef => &d.pair_ref,
            DfsphBuffer::PairCount => &d.pair_count,
            DfsphBuffer::Factor => &d.factor,
            DfsphBuffer::Delta => &d.delta,
            DfsphBuffer::Control => &d.control,
        }
    }
}

/// DFSPH's own buffers (see `shaders/shared/dfsph.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DfsphBuffer {
    /// The scalar s of each pair's m ∇W_ij = s (x_i − x_j) (`f32`; x_j the ghost's position
    /// for a ghost), slot k of particle i at k n + i.
    PairScale,
    /// Each pair's neighbour slot (low 27 bits) and, above them, its ghost's mirror
    /// (a + 3 b + 9 d, the option of each axis: 0 none, 1 and 2 the first and second wall
    /// of `mirrors_of`; 0 for a real neighbour).
    PairRef,
    /// Pairs of each sorted particle.
    PairCount,
    /// The factor of each sorted particle.
    Factor,
    /// Each sorted particle's position (xyz, as the step's search found it) and the last
    /// iteration's δ (w), `vec4<f32>`: one read of a neighbour in the kick.
    Delta,
    /// The control block ([`GpuDfsphControl`]).
    Control,
}

fn lap(since: Instant, total: &mut Duration) -> Instant {
    let now = Instant::now();
    *total += now - since;
    now
}

fn pair_buffer(
    device: &wgpu::Device,
    label: &str,
    n: u32,
    capacity: u32,
    bytes: u64,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: (n as u64 * capacity as u64 * bytes).max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

/// Particles a pair word can name (`PAIR_SLOT_MASK` + 1 of `shaders/shared/dfsph.wgsl`).
const PAIR_SLOTS: u64 = 1 << 27;

/// The pair slots of `n` particles must fit one binding (each of the two pair arrays holds a
/// word a slot), and a pair word must name any of the particles.
fn check_pairs(device: &wgpu::Device, n: u32, capacity: u32) -> Result<(), GpuError> {
    if n as u64 > PAIR_SLOTS {
        return Err(GpuError::TooLarge {
            what: format!("DFSPH's pair words for {n} particles"),
            needed: n as u64,
            limit: PAIR_SLOTS,
            limit_name: "the 27-bit particle slot of a DFSPH pair",
        });
    }
    let limits = device.limits();
    let bytes = n as u64 * capacity as u64 * 4;
    for (limit, name) in [
        (
            limits.max_storage_buffer_binding_size,
            "max_storage_buffer_binding_size",
        ),
        (limits.max_buffer_size, "max_buffer_size"),
    ] {
        if bytes > limit {
            return Err(GpuError::TooLarge {
                what: format!("the DFSPH pairs of {n} particles ({capacity} slots each)"),
                needed: bytes,
                limit,
                limit_name: name,
            });
        }
    }
    Ok(())
}

impl DfsphBuffers {
    fn new(device: &wgpu::Device, uniform: &GpuDfsphParams, n: u32, partials: u32) -> Self {
        use wgpu::util::DeviceExt;
        use wgpu::BufferUsages as U;
        let array = |label: &str, count: u32, bytes: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (count.max(1) as u64 * bytes).max(16),
                usage: U::STORAGE | U::COPY_SRC | U::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let capacity = uniform.capacity;
        Self {
            uniform: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sph.dfsph.params"),
                contents: &uniform.to_bytes(),
                usage: U::UNIFORM | U::COPY_DST,
            }),
            pair_scale: pair_buffer(device, "sph.dfsph.pair_scale", n, capacity, 4),
            pair_ref: pair_buffer(device, "sph.dfsph.pair_ref", n, capacity, 4),
            pair_count: array("sph.dfsph.pair_count", n, 4),
            control: array(
                "sph.dfsph.control",
                1,
                std::mem::size_of::<GpuDfsphControl>() as u64,
            ),
            factor: array("sph.dfsph.factor", n, 4),
            delta: array("sph.dfsph.pos_delta", n, 16),
            partials: array("sph.dfsph.partials", partials, 4),
            applied: array("sph.dfsph.applied", n, 4),
            accel: array("sph.dfsph.accel", n, 16),
        }
    }
}
