//! The solvers `sph` can drive, behind one trait.
//!
//! A backend is a [`BackendKind`] (the `--backend` value) and a [`Solver`] that [`create`]
//! makes for a scene: the CPU reference solver (here) or sph-wgpu's compute passes
//! (`gpu.rs`). `auto` takes a hardware GPU where wgpu finds one ([`auto_context`], which
//! `sph mesh` shares), else the CPU. Another backend adds a variant, a `Solver`
//! implementation and an arm in [`create`]; the subcommands need no change.

use crate::solve_stats::SolveStats;
use anyhow::Result;
use clap::ValueEnum;
use sph_core::diagnostics::Diagnostics;
use sph_core::grid::Grid;
use sph_core::reference::boundary::BodyForce;
use sph_core::reference::{CpuSolver, DfsphSolver, DfsphStep, ParticleSnapshot};
use sph_core::scene::Scene;
use sph_core::surface::{reconstruct, Mesh, SurfaceParams};
use sph_core::{Derived, SimParams, Solver as SolverKind};
use std::time::Duration;

/// The `--backend` choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendKind {
    /// The CPU reference solver (all cores, through rayon).
    Cpu,
    /// The WGSL compute passes of sph-wgpu on the adapter chosen by WGPU_ADAPTER_NAME and
    /// WGPU_BACKEND, else the best GPU, else a CPU adapter (lavapipe).
    Gpu,
    /// The default: a hardware GPU when wgpu finds one, else the CPU reference with a note. A
    /// software adapter (lavapipe) is not taken, as the CPU reference is faster on the same
    /// cores; `--backend gpu`, or naming it in WGPU_ADAPTER_NAME, takes it.
    Auto,
}

impl BackendKind {
    /// The name used on the command line and in output files.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Cpu => "cpu",
            BackendKind::Gpu => "gpu",
            BackendKind::Auto => "auto",
        }
    }
}

/// What a solver is and runs, fixed when it is made.
pub struct SolverInfo {
    /// The backend's name, as on the command line.
    pub backend: &'static str,
    /// What computes it: a CPU model and thread count, or a GPU adapter.
    pub adapter: String,
    /// Number of particles.
    pub particles: usize,
    /// The parameters in use.
    pub params: SimParams,
    /// Mass, time step, sound speed.
    pub derived: Derived,
    /// The neighbour grid: its cells and buckets (hashed in a box much larger than the fluid).
    pub grid: Grid,
}

/// A running simulation, whatever computes it.
pub trait Solver {
    /// The backend, the adapter, the particle count and the parameters.
    fn info(&self) -> &SolverInfo;
    /// The backend's name, as on the command line.
    fn backend(&self) -> &'static str {
        self.info().backend
    }
    /// What computes it: a CPU model and thread count, or a GPU adapter.
    fn adapter(&self) -> &str {
        &self.info().adapter
    }
    /// Number of particles.
    fn len(&self) -> usize {
        self.info().particles
    }
    /// The parameters in use.
    fn params(&self) -> &SimParams {
        &self.info().params
    }
    /// Mass, time step, sound speed.
    fn derived(&self) -> &Derived {
        &self.info().derived
    }
    /// How its steps fall in time: a fixed Δt, or adaptive within bounds.
    fn clock(&self) -> Clock {
        Clock::Fixed {
            dt: self.derived().dt,
        }
    }
    /// Advances toward the simulated time `until` \[s\] (infinite: no bound): at most `n`
    /// steps, and none past `until`. A fixed-Δt solver stops at the last whole step that does
    /// not pass it (frames are whole numbers of its steps); an adaptive one shortens the step
    /// that would pass it to end there exactly. Returns what the steps did.
    fn advance(&mut self, n: u64, until: f64) -> Result<Advanced>;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// Simulated time \[s\]: steps · Δt for a fixed-Δt solver; an adaptive one keeps its own.
    fn time(&self) -> f64 {
        self.steps() as f64 * self.derived().dt as f64
    }
    /// The force of the fluid on each mesh obstacle now, in the scene's order (empty
    /// without obstacles).
    fn obstacle_forces(&self) -> Vec<BodyForce> {
        Vec::new()
    }
    /// Boundary particles of each mesh obstacle (empty without obstacles).
    fn boundary_counts(&self) -> Vec<usize> {
        Vec::new()
    }
    /// Times a step carried a particle into an obstacle and the guard put it back.
    fn kept_out(&self) -> u64 {
        0
    }
    /// Bytes of the GPU buffers the scene holds (`None` on the CPU).
    fn gpu_bytes(&self) -> Option<u64> {
        None
    }
    /// Totals of the adaptive solves since the solver was made (`None` for a fixed-Δt one).
    fn solve_totals(&self) -> Option<SolveStats> {
        None
    }
    /// The particles, ordered by id, at the current time.
    fn snapshot(&mut self) -> Result<ParticleSnapshot>;
    /// Energy, momentum, density range and the guards at the current time.
    fn diagnostics(&mut self) -> Result<Diagnostics>;
    /// Mean neighbour count at the current time.
    fn mean_neighbours(&mut self) -> Result<f64>;
    /// Time spent in each pass since the solver was made, in step order.
    fn pass_times(&self) -> Vec<(String, Duration)>;
    /// Stops timing each pass, where that costs time of its own (GPU timestamps split a step
    /// into one compute pass per stage); later steps then run as they would untimed.
    fn stop_pass_timing(&mut self) {}
    /// Whether [`Solver::stop_pass_timing`] changes how steps run.
    fn pass_timing_costs(&self) -> bool {
        false
    }
    /// The fluid's surface mesh now; `snap` is the current snapshot. By default the CPU
    /// reference meshes the snapshot; the GPU backend meshes its own particle buffer.
    fn surface(&mut self, snap: &ParticleSnapshot, params: &SurfaceParams) -> Result<Mesh> {
        Ok(reconstruct(&snap.pos, self.params().spacing, params)?)
    }
}

/// How a solver's steps fall in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Clock {
    /// Every step is `dt` long \[s\] (WCSPH).
    Fixed { dt: f32 },
    /// Each step takes the CFL Δt within `dt_min` … `dt_max` \[s\] (DFSPH); only a step
    /// shortened to end on a frame's time may be shorter.
    Adaptive { dt_min: f32, dt_max: f32 },
}

/// What a call of [`Solver::advance`] did.
#[derive(Debug, Default)]
pub struct Advanced {
    /// Steps taken.
    pub steps: u64,
    /// What each adaptive step did, in order (empty for a fixed-Δt solver).
    pub dfsph: Vec<DfsphStep>,
}

/// The whole steps of `dt` from step `steps` that reach `until` without passing it, at most
/// `n` (a frame of a fixed-Δt solver ends at a whole step: rounding absorbs the last bits of
/// k · steps_per_frame · dt).
pub fn fixed_steps(steps: u64, dt: f32, n: u64, until: f64) -> u64 {
    if until.is_infinite() {
        return n;
    }
    let left = ((until - steps as f64 * dt as f64) / dt as f64).round();
    if left <= 0.0 {
        0
    } else {
        (left as u64).min(n)
    }
}

/// Wall time per step of each pass \[ms\] over `steps` steps, from the pass times before and
/// after them.
pub fn pass_ms_per_step(
    before: &[(String, Duration)],
    after: Vec<(String, Duration)>,
    steps: u64,
) -> Vec<(String, f64)> {
    after
        .into_iter()
        .zip(before)
        .map(|((name, after), (_, before))| {
            let ms = (after - *before).as_secs_f64() * 1e3 / steps.max(1) as f64;
            (name, ms)
        })
        .collect()
}

/// Makes the solver of `kind` for `scene` (the scene is validated here), the scene's
/// `solver` (WCSPH or DFSPH) on it.
pub fn create(kind: BackendKind, scene: &Scene) -> Result<Box<dyn Solver>> {
    if scene.params.solver == SolverKind::Dfsph {
        // The GPU DFSPH passes have no mesh obstacles yet.
        return on_backend(
            kind,
            || Ok(Box::new(CpuDfsph::new(DfsphSolver::new(scene)?))),
            |ctx| Ok(Box::new(crate::gpu_dfsph::GpuDfsph::new(ctx, scene)?)),
        );
    }
    // The GPU refuses obstacles only past what its uniform block holds.
    on_backend(
        kind,
        || Ok(Box::new(Cpu::new(CpuSolver::new(scene)?))),
        |ctx| Ok(Box::new(crate::gpu::Gpu::new(ctx, scene)?)),
    )
}

/// The CPU solver, the GPU one on a headless device, or for `--backend auto` the GPU one on
/// a hardware adapter, falling back to the CPU (with a note) without one or where the GPU
/// refuses the scene's mesh obstacles.
fn on_backend(
    kind: BackendKind,
    cpu: impl FnOnce() -> Result<Box<dyn Solver>>,
    gpu: impl FnOnce(sph_wgpu::GpuContext) -> Result<Box<dyn Solver>>,
) -> Result<Box<dyn Solver>> {
    match kind {
        BackendKind::Cpu => cpu(),
        BackendKind::Gpu => gpu(sph_wgpu::create_headless()?),
        BackendKind::Auto => match auto_context("solving") {
            Some(ctx) => match gpu(ctx) {
                Ok(solver) => Ok(solver),
                Err(e) if unsupported_obstacles(&e) => {
                    crate::warn!("note: {e}; solving on the CPU");
                    cpu()
                }
                Err(e) => Err(e),
            },
            None => cpu(),
        },
    }
}

/// Whether `e` is the GPU's refusal of a scene's mesh obstacles.
fn unsupported_obstacles(e: &anyhow::Error) -> bool {
    matches!(
        e.downcast_ref::<sph_wgpu::GpuError>(),
        Some(sph_wgpu::GpuError::ObstaclesUnsupported { .. })
    )
}

/// The device `--backend auto` uses for `what`: a hardware adapter, or one named in
/// WGPU_ADAPTER_NAME; `None` (with a note on stderr) means the CPU.
pub fn auto_context(what: &str) -> Option<sph_wgpu::GpuContext> {
    match sph_wgpu::create_headless() {
        Ok(ctx) if ctx.info.device_type != sph_wgpu::wgpu::DeviceType::Cpu => Some(ctx),
        Ok(ctx) if std::env::var_os("WGPU_ADAPTER_NAME").is_some() => Some(ctx),
        Ok(ctx) => {
            crate::warn!(
                "note: only the software adapter {} is present; {what} on the CPU, which is faster here (--backend gpu takes it anyway)",
                ctx.info.name
            );
            None
        }
        Err(e) => {
            crate::warn!("warning: {e}; {what} on the CPU");
            None
        }
    }
}

struct Cpu {
    solver: CpuSolver,
    info: SolverInfo,
}

impl Cpu {
    fn new(solver: CpuSolver) -> Self {
        let info = SolverInfo {
            backend: BackendKind::Cpu.name(),
            adapter: sph_core::reference::describe_cpu(),
            particles: solver.len(),
            params: *solver.params(),
            derived: *solver.derived(),
            grid: *solver.grid(),
        };
        Self { solver, info }
    }
}

impl Solver for Cpu {
    fn info(&self) -> &SolverInfo {
        &self.info
    }
    fn advance(&mut self, n: u64, until: f64) -> Result<Advanced> {
        let steps = fixed_steps(self.solver.steps(), self.info.derived.dt, n, until);
        self.solver.run(steps);
        Ok(Advanced {
            steps,
            dfsph: Vec::new(),
        })
    }
    fn obstacle_forces(&self) -> Vec<BodyForce> {
        self.solver.obstacle_forces()
    }
    fn boundary_counts(&self) -> Vec<usize> {
        self.solver.boundary().map_or_else(Vec::new, |b| b.counts())
    }
    fn kept_out(&self) -> u64 {
        self.solver.kept_out()
    }
    fn steps(&self) -> u64 {
        self.solver.steps()
    }
    fn snapshot(&mut self) -> Result<ParticleSnapshot> {
        Ok(self.solver.snapshot())
    }
    fn diagnostics(&mut self) -> Result<Diagnostics> {
        Ok(self.solver.diagnostics())
    }
    fn mean_neighbours(&mut self) -> Result<f64> {
        Ok(self.solver.mean_neighbours())
    }
    fn pass_times(&self) -> Vec<(String, Duration)> {
        self.solver
            .pass_times()
            .named()
            .iter()
            .map(|&(n, d)| (n.to_owned(), d))
            .collect()
    }
}

/// The CPU reference DFSPH solver.
struct CpuDfsph {
    solver: DfsphSolver,
    info: SolverInfo,
    totals: SolveStats,
}

impl CpuDfsph {
    fn new(solver: DfsphSolver) -> Self {
        let info = SolverInfo {
            backend: BackendKind::Cpu.name(),
            adapter: sph_core::reference::describe_cpu(),
            particles: solver.len(),
            params: *solver.params(),
            derived: *solver.derived(),
            grid: *solver.grid(),
        };
        Self {
            solver,
            info,
            totals: SolveStats::default(),
        }
    }
}

impl Solver for CpuDfsph {
    fn info(&self) -> &SolverInfo {
        &self.info
    }
    fn clock(&self) -> Clock {
        Clock::Adaptive {
            dt_min: self.info.params.dfsph.dt_min,
            dt_max: self.solver.dt_cap(),
        }
    }
    fn advance(&mut self, n: u64, until: f64) -> Result<Advanced> {
        let mut done = Advanced::default();
        while done.steps < n && self.solver.time() < until {
            let step = self.solver.step_toward(until)?;
            self.totals.add(&step, &self.info.params.dfsph);
            done.dfsph.push(step);
            done.steps += 1;
        }
        Ok(done)
    }
    fn steps(&self) -> u64 {
        self.solver.totals().steps
    }
    fn time(&self) -> f64 {
        self.solver.time()
    }
    fn solve_totals(&self) -> Option<SolveStats> {
        Some(self.totals)
    }
    fn obstacle_forces(&self) -> Vec<BodyForce> {
        self.solver.obstacle_forces()
    }
    fn boundary_counts(&self) -> Vec<usize> {
        self.solver.boundary().map_or_else(Vec::new, |b| b.counts())
    }
    fn kept_out(&self) -> u64 {
        self.solver.kept_out()
    }
    fn snapshot(&mut self) -> Result<ParticleSnapshot> {
        Ok(self.solver.snapshot())
    }
    fn diagnostics(&mut self) -> Result<Diagnostics> {
        Ok(self.solver.diagnostics())
    }
    fn mean_neighbours(&mut self) -> Result<f64> {
        let s = self.solver.snapshot();
        Ok(s.mean_neighbours())
    }
    fn pass_times(&self) -> Vec<(String, Duration)> {
        let t = self.solver.pass_times();
        [
            ("divergence", t.divergence),
            ("forces", t.forces),
            ("density_solve", t.density_solve),
            ("integrate", t.integrate),
            ("sort", t.sort),
            ("density_factor", t.density_factor),
        ]
        .into_iter()
        .map(|(n, d)| (n.to_owned(), d))
        .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::fixed_steps;

    #[test]
    fn fixed_steps_end_a_frame_on_its_whole_step() {
        let dt = 6.6e-5_f32;
        let spf = 253;
        let interval = spf as f64 * dt as f64;
        // Frame 7 ends at step 7 · 253 whatever the chunk; a chunk never passes it.
        assert_eq!(fixed_steps(6 * spf, dt, 1000, 7.0 * interval), spf);
        assert_eq!(fixed_steps(6 * spf + 200, dt, 1000, 7.0 * interval), 53);
        assert_eq!(fixed_steps(6 * spf, dt, 40, 7.0 * interval), 40);
        assert_eq!(fixed_steps(7 * spf, dt, 40, 7.0 * interval), 0);
        assert_eq!(fixed_steps(3, dt, 40, f64::INFINITY), 40);
    }
}
