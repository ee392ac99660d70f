//! `sph bench`: time solver steps, in total and per pass. For DFSPH (adaptive steps) also
//! what the timed steps did: their Δt, the iterations of each solve and the density error.

use crate::backend::{self, BackendKind, Clock, Solver};
use crate::run::{load_scene, FormulationArg};
use crate::solve_stats::{SolveRecord, SolveStats};
use crate::solver_args::SolverArgs;
use anyhow::{ensure, Context, Result};
use clap::Args;
use serde::ser::{Serialize, SerializeMap, Serializer};
use sph_core::scene::Scene;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// A built-in scene name or a scene TOML file.
    #[arg(default_value = "dam_break")]
    pub scene: String,
    /// Which solver to time.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendKind,
    /// Rescale the scene to about this many particles [default: the scene's own count].
    #[arg(long)]
    pub particles: Option<usize>,
    /// Timed steps.
    #[arg(long, default_value_t = 100)]
    pub steps: u64,
    /// Untimed steps first (caches, thread pool, the first sort).
    #[arg(long, default_value_t = 5)]
    pub warmup: u64,
    /// SPH equations, instead of the scene's.
    #[arg(long, value_enum)]
    pub formulation: Option<FormulationArg>,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Print one JSON line instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Pass name → ms per step, serialised as a JSON object in step order.
struct Passes(Vec<(String, f64)>);

impl Serialize for Passes {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

#[derive(serde::Serialize)]
struct Report<'a> {
    backend: &'a str,
    adapter: &'a str,
    scene: &'a str,
    /// The pressure solver: "wcsph" or "dfsph".
    solver: &'static str,
    formulation: &'static str,
    particles: usize,
    warmup: u64,
    steps: u64,
    /// The time step \[s\]: WCSPH's fixed one, DFSPH's mean over the timed steps.
    dt: f32,
    /// Wall time per simulated second of the timed steps \[s\].
    wall_s_per_simulated_s: f64,
    /// DFSPH: what the timed steps did (absent for WCSPH).
    #[serde(skip_serializing_if = "Option::is_none")]
    dfsph: Option<SolveRecord>,
    /// Wall time per step with every pass timed (GPU: one compute pass per stage).
    ms_per_step: f64,
    psps: f64,
    /// The same steps again untimed (GPU: each chunk of steps in one compute pass), where
    /// timing changes how steps run; `null` otherwise.
    ms_per_step_untimed: Option<f64>,
    psps_untimed: Option<f64>,
    mean_neighbours: f64,
    /// The neighbour grid: cells per axis, the buckets of its per-cell arrays, and whether
    /// its columns are hashed (a box much larger than the fluid).
    grid: GridRecord,
    /// GPU: bytes of every buffer the scene holds, and per particle (`null` on the CPU).
    gpu_bytes: Option<u64>,
    bytes_per_particle: Option<f64>,
    passes: Passes,
}

/// `Report::grid`.
#[derive(serde::Serialize)]
struct GridRecord {
    dims: [u32; 3],
    cells: u64,
    buckets: usize,
    hashed: bool,
}

impl From<&sph_core::grid::Grid> for GridRecord {
    fn from(g: &sph_core::grid::Grid) -> Self {
        Self {
            dims: g.dims.to_array(),
            cells: g.dense_cells(),
            buckets: g.num_cells(),
            hashed: g.is_hashed(),
        }
    }
}

/// The header lines of the table.
fn print_setup(args: &BenchArgs, scene: &Scene, solver: &dyn Solver) {
    let dt = match solver.clock() {
        Clock::Fixed { dt } => format!("dt {dt:.3e} s"),
        Clock::Adaptive { dt_min, dt_max } => {
            format!("dt adaptive within {dt_min:.1e} … {dt_max:.3e} s")
        }
    };
    crate::say!(
        "sph bench: scene {}, {} particles, solver {}, formulation {}, {dt}",
        scene.name,
        solver.len(),
        solver.params().solver.name(),
        solver.params().formulation.name(),
    );
    crate::say!("  backend {}: {}", solver.backend(), solver.adapter());
    let g = &solver.info().grid;
    crate::say!(
        "  grid {}×{}×{} cells in {} buckets{}",
        g.dims.x,
        g.dims.y,
        g.dims.z,
        g.num_cells(),
        if g.is_hashed() {
            " (hashed: a box much larger than its fluid)"
        } else {
            ""
        }
    );
    crate::say!(
        "  {} warm-up steps, then {} timed steps",
        args.warmup,
        args.steps
    );
}

/// Steps taken whatever their time.
fn step(solver: &mut dyn Solver, steps: u64) -> Result<()> {
    solver.advance(steps, f64::INFINITY)?;
    Ok(())
}

/// Wall time of `steps` steps \[s\], and what they did where the steps are adaptive.
fn time_steps(solver: &mut dyn Solver, steps: u64) -> Result<(f64, SolveStats)> {
    let t = Instant::now();
    let done = solver.advance(steps, f64::INFINITY)?;
    let wall = t.elapsed().as_secs_f64();
    let mut stats = SolveStats::default();
    let p = solver.params().dfsph;
    done.dfsph.iter().for_each(|s| stats.add(s, &p));
    Ok((wall, stats))
}

/// Times `args.steps` steps after the warm-up, each pass too; then, where timing the passes
/// changes how steps run, the same again untimed.
fn measure<'a>(
    args: &BenchArgs,
    scene: &'a Scene,
    solver: &'a mut dyn Solver,
) -> Result<Report<'a>> {
    let n = solver.len();
    step(solver, args.warmup)?;
    let before = solver.pass_times();
    let (wall, stats) = time_steps(solver, args.steps)?;
    let passes = backend::pass_ms_per_step(&before, solver.pass_times(), args.steps);
    let untimed = if solver.pass_timing_costs() {
        solver.stop_pass_timing();
        step(solver, args.warmup)?;
        Some(time_steps(solver, args.steps)?.0)
    } else {
        None
    };
    let (dt, dfsph) = match solver.clock() {
        Clock::Fixed { dt } => (dt, None),
        Clock::Adaptive { .. } => {
            let r = stats.record();
            (r.map_or(0.0, |r| r.dt_mean as f32), r)
        }
    };
    let simulated = match solver.clock() {
        Clock::Fixed { dt } => dt as f64 * args.steps as f64,
        Clock::Adaptive { .. } => stats.simulated(),
    };
    let mean_neighbours = solver.mean_neighbours()?;
    let gpu_bytes = solver.gpu_bytes();
    let solver: &'a dyn Solver = solver;
    Ok(Report {
        backend: solver.backend(),
        adapter: solver.adapter(),
        scene: &scene.name,
        solver: solver.params().solver.name(),
        formulation: solver.params().formulation.name(),
        particles: n,
        warmup: args.warmup,
        steps: args.steps,
        dt,
        wall_s_per_simulated_s: wall / simulated,
        dfsph,
        ms_per_step: wall * 1e3 / args.steps as f64,
        psps: n as f64 * args.steps as f64 / wall,
        ms_per_step_untimed: untimed.map(|w| w * 1e3 / args.steps as f64),
        psps_untimed: untimed.map(|w| n as f64 * args.steps as f64 / w),
        mean_neighbours,
        grid: (&solver.info().grid).into(),
        gpu_bytes,
        bytes_per_particle: gpu_bytes.map(|b| b as f64 / n as f64),
        passes: Passes(passes),
    })
}

/// The table: each pass's ms per step and share, the totals, the throughput.
fn print_table(report: &Report) {
    let ms_per_step = report.ms_per_step;
    // The name column fits the longest stage name (the boundary stages' run to 25).
    let w = report
        .passes
        .0
        .iter()
        .map(|(name, _)| name.chars().count())
        .chain([14])
        .max()
        .unwrap_or(14)
        + 1;
    crate::say!();
    crate::say!("  {:<w$}{:>10}{:>8}", "pass", "ms/step", "share");
    let sum: f64 = report.passes.0.iter().map(|p| p.1).sum();
    for (name, ms) in &report.passes.0 {
        crate::say!(
            "  {name:<w$}{ms:>10.3}{:>7.1}%",
            100.0 * ms / ms_per_step.max(f64::MIN_POSITIVE)
        );
    }
    crate::say!("  {:<w$}{sum:>10.3}", "sum of passes");
    crate::say!("  {:<w$}{ms_per_step:>10.3}", "total (wall)");
    if let Some(ms) = report.ms_per_step_untimed {
        crate::say!(
            "  {:<w$}{ms:>10.3}   (the same steps untimed, one compute pass per chunk)",
            "untimed (wall)"
        );
    }
    crate::say!();
    crate::say!("  particle·steps/s  {:.3e}", report.psps);
    if let Some(psps) = report.psps_untimed {
        crate::say!("  untimed           {psps:.3e}");
    }
    crate::say!("  mean neighbours   {:.1}", report.mean_neighbours);
    if let (Some(b), Some(per)) = (report.gpu_bytes, report.bytes_per_particle) {
        crate::say!(
            "  GPU memory        {:.1} MiB, {per:.1} B per particle",
            b as f64 / (1 << 20) as f64
        );
    }
    crate::say!(
        "  wall s per simulated s  {:.3} (dt {:.3e} s)",
        report.wall_s_per_simulated_s,
        report.dt
    );
    if let Some(r) = &report.dfsph {
        crate::say!(
            "  dfsph: dt {:.3e} … {:.3e} s; iterations per step: divergence {:.1} (max {}), density {:.1} (max {}); density error {:.2e} mean, {:.2e} max",
            r.dt_min,
            r.dt_max,
            r.divergence_iterations_mean,
            r.divergence_iterations_max,
            r.density_iterations_mean,
            r.density_iterations_max,
            r.density_error_mean,
            r.density_error_max
        );
    }
}

pub fn bench(args: BenchArgs) -> Result<()> {
    ensure!(args.steps > 0, "--steps must be at least 1");
    let scene = load_scene(
        &args.scene,
        args.particles,
        args.formulation,
        &args.solver,
        None,
    )?;
    let mut solver = backend::create(args.backend, &scene)
        .with_context(|| format!("cannot start the {} backend", args.backend.name()))?;
    if !args.json {
        print_setup(&args, &scene, solver.as_ref());
    }
    let report = measure(&args, &scene, solver.as_mut())?;
    if args.json {
        crate::say!("{}", serde_json::to_string(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}
