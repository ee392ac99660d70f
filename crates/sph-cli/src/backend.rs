//! The solvers `sph` can drive, behind one trait.
//!
//! A backend is a [`BackendKind`] (the `--backend` value) and a [`Solver`] that [`create`]
//! makes for a scene: the CPU reference solver (here) or sph-wgpu's compute passes
//! (`gpu.rs`). `auto` takes a hardware GPU where wgpu finds one ([`auto_context`], which
//! `sph mesh` shares), else the CPU. Another backend adds a variant, a `Solver`
//! implementation and an arm in [`create`]; the subcommands need no change.

use anyhow::Result;
use clap::ValueEnum;
use sph_core::diagnostics::Diagnostics;
use sph_core::reference::{CpuSolver, ParticleSnapshot};
use sph_core::scene::Scene;
use sph_core::surface::{reconstruct, Mesh, SurfaceParams};
use sph_core::{Derived, SimParams};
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
    /// Advances `n` time steps.
    fn step(&mut self, n: u64) -> Result<()>;
    /// Steps taken.
    fn steps(&self) -> u64;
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

/// Makes the solver of `kind` for `scene` (the scene is validated here).
pub fn create(kind: BackendKind, scene: &Scene) -> Result<Box<dyn Solver>> {
    let cpu = || -> Result<Box<dyn Solver>> { Ok(Box::new(Cpu::new(CpuSolver::new(scene)?))) };
    match kind {
        BackendKind::Cpu => cpu(),
        BackendKind::Gpu => Ok(Box::new(crate::gpu::Gpu::new(
            sph_wgpu::create_headless()?,
            scene,
        )?)),
        BackendKind::Auto => match auto_context("solving") {
            Some(ctx) => Ok(Box::new(crate::gpu::Gpu::new(ctx, scene)?)),
            None => cpu(),
        },
    }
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
        };
        Self { solver, info }
    }
}

impl Solver for Cpu {
    fn info(&self) -> &SolverInfo {
        &self.info
    }
    fn step(&mut self, n: u64) -> Result<()> {
        self.solver.run(n);
        Ok(())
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
