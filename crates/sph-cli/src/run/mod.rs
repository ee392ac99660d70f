//! `sph run`: simulate a scene, write one particle file per frame and a summary.
//!
//! [`run`] reads as its steps: load the scene, prepare the output folder, start the solver,
//! plan the frames and say so, run the frame loop ([`frame_loop`]), write summary.json
//! ([`summary`]) and report. Ctrl-C is handled in [`crate::interrupt`], the folder in [`output`].

mod frame_loop;
mod output;
mod solve_watch;
mod summary;

use crate::backend::{self, BackendKind, Clock, Solver};
use crate::frames::{self, MeshFormat, ParticleFormat};
use crate::interrupt::{self, Interrupted};
use crate::mesh::SurfaceArgs;
use crate::png::{PngFrames, PngView};
use crate::solver_args::SolverArgs;
use anyhow::{ensure, Context, Result};
use clap::{Args, ValueEnum};
use frame_loop::{FrameLoop, Setting};
use sph_core::params::FrameSteps;
use sph_core::scene::Scene;
use sph_core::surface::SurfaceParams;
use sph_core::{Derived, Formulation, SimParams, Solver as SolverKind};
use std::path::{Path, PathBuf};
use summary::{Outcome, Summary};

/// `--formulation` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FormulationArg {
    /// One kernel (Wendland C2) for density and pressure gradient, symmetric pressure term.
    Consistent,
    /// The original program's equations (poly6 density, spiky gradient).
    Classic,
}

impl From<FormulationArg> for Formulation {
    fn from(f: FormulationArg) -> Self {
        match f {
            FormulationArg::Consistent => Formulation::Consistent,
            FormulationArg::Classic => Formulation::Classic,
        }
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// A built-in scene name (see `sph scenes`) or a scene TOML file.
    #[arg(default_value = "dam_break")]
    pub scene: String,
    /// Frames to simulate after the initial state; frame 0 (the initial state) is written too.
    /// At most 1 000 000, and 10^10 steps in all.
    #[arg(long, default_value_t = 60)]
    pub frames: u32,
    /// Frames per simulated second. WCSPH: each frame advances round((1/fps)/dt) steps, at
    /// most 10 000 000. DFSPH: frame k is at k/fps exactly (the step that would pass it is
    /// shortened to end there).
    #[arg(long, default_value_t = 60.0)]
    pub fps: f64,
    /// Output folder [default: output/SCENE, SCENE the scene's name]. A run locks it: a second
    /// run (or `sph mesh`) into the same folder is refused, naming the first one's pid. Once the run has
    /// started (every check passed), it removes the files an earlier run left there under
    /// the names `sph run` writes (particles_NNNN.ply/.vtk/.vtu/.xyz, particles.pvd,
    /// mesh_NNNN.obj/.ply, frame_NNNN.png, summary.json, and the plot_*.png of `sph plot`), so the folder holds this run's files only; any other
    /// file stays.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Which solver computes the run.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendKind,
    /// Time step in seconds, instead of the one chosen from the stability limits (a step past
    /// those limits, or below 1e-9 s, is refused). WCSPH only: DFSPH picks each step's own.
    #[arg(long)]
    pub dt: Option<f32>,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Rescale the scene's spacing (and h) to hold about this many particles.
    #[arg(long)]
    pub particles: Option<usize>,
    /// SPH equations, instead of the scene's.
    #[arg(long, value_enum)]
    pub formulation: Option<FormulationArg>,
    /// Format of the particle files.
    #[arg(long, value_enum, default_value = "ply")]
    pub format: ParticleFormat,
    /// Also write each frame's surface mesh, mesh_0000.obj … (on the GPU with --backend gpu).
    #[arg(long)]
    pub mesh: bool,
    /// Format of the --mesh files.
    #[arg(long, value_enum, default_value = "obj", requires = "mesh")]
    pub mesh_format: MeshFormat,
    #[command(flatten)]
    pub surface: SurfaceArgs,
    /// Also write each frame rendered as sph-viewer draws it, frame_0000.png … (needs an adapter).
    #[arg(long)]
    pub png: bool,
    /// Size of the --png pictures, WxH.
    #[arg(long, default_value = "1280x720", value_parser = sph_viewer::parse_size)]
    pub png_size: (u32, u32),
    /// What the --png pictures show.
    #[arg(long, value_enum, default_value = "particles", requires = "png")]
    pub png_view: crate::png::PngView,
}

/// Loads a scene and applies `--particles`, `--formulation`, the solver flags and `--dt` (in
/// that order, so that a given dt is used as given).
pub fn load_scene(
    name: &str,
    particles: Option<usize>,
    formulation: Option<FormulationArg>,
    solver: &SolverArgs,
    dt: Option<f32>,
) -> Result<Scene> {
    load_scene_derived(name, particles, formulation, solver, dt).map(|(scene, _)| scene)
}

/// [`load_scene`], with the values derived for its particles (the time step among them).
/// Its warnings (overlapping shapes) go to stderr.
pub fn load_scene_derived(
    name: &str,
    particles: Option<usize>,
    formulation: Option<FormulationArg>,
    solver: &SolverArgs,
    dt: Option<f32>,
) -> Result<(Scene, Derived)> {
    let mut scene = Scene::load(name).with_context(|| format!("cannot load scene '{name}'"))?;
    for w in scene.warnings() {
        crate::warn!("warning: scene '{}': {w}", scene.name);
    }
    if let Some(n) = particles {
        ensure!(n > 0, "--particles must be at least 1");
        scene = scene.with_particles(n);
    }
    if let Some(f) = formulation {
        scene.params.formulation = f.into();
    }
    solver
        .apply(&mut scene.params)
        .with_context(|| format!("scene '{name}'"))?;
    if let Some(dt) = dt {
        ensure!(
            scene.params.solver == SolverKind::Wcsph,
            "--dt sets the fixed step of WCSPH; DFSPH picks each step's Δt (CFL, --dfsph-cfl, within dfsph.dt_min … --dt-max)"
        );
        scene.params.dt = Some(dt);
    }
    // Scene::particles checks the parameters too (a bad dt may be refused there already).
    let invalid = || {
        let mut flags = String::new();
        if let Some(n) = particles {
            flags += &format!(" with --particles {n}");
        }
        if let Some(dt) = dt {
            flags += &format!(" with --dt {dt:?}");
        }
        for f in solver.dfsph_flags() {
            flags += &format!(" with {f}");
        }
        format!("scene '{name}'{flags} is not valid")
    };
    let initial = scene.particles().with_context(invalid)?;
    let derived = scene.derive(&initial).with_context(invalid)?;
    Ok((scene, derived))
}

/// How the run's frames fall on the solver's steps.
struct Plan {
    /// How the solver steps.
    clock: Clock,
    /// Fixed Δt: round((1/fps)/dt), at least 1; adaptive: `None`.
    steps_per_frame: Option<u64>,
    /// Simulated time between frames \[s\]: steps_per_frame · dt with a fixed Δt, 1/fps
    /// with an adaptive one. Frame k is at k times this.
    frame_interval: f64,
    /// Steps in all, with a fixed Δt.
    total_steps: Option<u64>,
}

/// How a solver for `params` will step, before it is made (to bound the counts before a
/// folder is touched): the fixed Δt, or DFSPH's bounds (its `dt_max`: the solver may cap it
/// further, and the plan is checked again with the solver's own [`Solver::clock`]).
fn expected_clock(params: &SimParams, derived: &Derived) -> Clock {
    match params.solver {
        SolverKind::Wcsph => Clock::Fixed { dt: derived.dt },
        SolverKind::Dfsph => Clock::Adaptive {
            dt_min: params.dfsph.dt_min,
            dt_max: params.dfsph.dt_max,
        },
    }
}

impl Plan {
    /// Every count bounded ([`FrameSteps`]; an adaptive clock at its longest step), before a
    /// folder is touched.
    fn new(args: &RunArgs, clock: Clock) -> Result<Self> {
        let dt = match clock {
            Clock::Fixed { dt } => dt,
            Clock::Adaptive { dt_max, .. } => dt_max,
        };
        let FrameSteps {
            steps_per_frame,
            total_steps,
        } = FrameSteps::new(args.fps, dt, args.frames).with_context(|| {
            format!(
                "--frames {} at --fps {:?} cannot be run with dt {dt:e} s",
                args.frames, args.fps
            )
        })?;
        Ok(match clock {
            Clock::Fixed { dt } => Self {
                clock,
                steps_per_frame: Some(steps_per_frame),
                frame_interval: steps_per_frame as f64 * dt as f64,
                total_steps: Some(total_steps),
            },
            Clock::Adaptive { .. } => Self {
                clock,
                steps_per_frame: None,
                frame_interval: 1.0 / args.fps,
                total_steps: None,
            },
        })
    }
}

/// Says what the run will do: scene, particles, time step, frames, backend, files.
fn print_plan(
    args: &RunArgs,
    scene: &Scene,
    solver: &dyn Solver,
    plan: &Plan,
    out: &Path,
    surface: &SurfaceParams,
) {
    let (p, d) = (solver.params(), solver.derived());
    let source = if scene.name != args.scene {
        format!(" from {}", args.scene)
    } else {
        String::new()
    };
    crate::say!(
        "sph run: scene {} ({}){source}",
        scene.name,
        scene.description
    );
    crate::say!(
        "  {} particles, spacing {} m, h {} m, mass {:.4e} kg, formulation {}",
        solver.len(),
        p.spacing,
        p.h,
        d.mass,
        p.formulation.name()
    );
    let simulated = plan.frame_interval * args.frames as f64;
    match plan.clock {
        Clock::Fixed { dt } => {
            let (limit, which) = d.limits.tightest();
            crate::say!(
                "  solver wcsph, dt {dt:.4e} s ({}; {which} limit {limit:.4e} s), sound speed {:.2} m/s",
                if p.dt.is_some() { "given" } else { "chosen" },
                d.sound_speed
            );
            crate::say!(
                "  {} frames at {} fps: {} steps per frame, {} steps, {simulated:.4} s simulated",
                args.frames,
                args.fps,
                plan.steps_per_frame.unwrap_or(0),
                plan.total_steps.unwrap_or(0),
            );
        }
        Clock::Adaptive { dt_min, dt_max } => {
            let f = &p.dfsph;
            crate::say!(
                "  solver dfsph: dt = {} h/v_max within {dt_min:.1e} … {dt_max:.4e} s; density tolerance {:e}, {} … {} iterations; divergence solve {}",
                f.cfl,
                f.density_tolerance,
                f.min_iterations,
                f.max_iterations,
                if f.divergence {
                    format!("tolerance {:e}", f.divergence_tolerance)
                } else {
                    "off".to_owned()
                }
            );
            crate::say!(
                "  {} frames at {} fps: one every {:.6} s, {simulated:.4} s simulated (each frame's last step shortened to end on it)",
                args.frames,
                args.fps,
                plan.frame_interval,
            );
        }
    }
    crate::say!("  backend {}: {}", solver.backend(), solver.adapter());
    crate::say!(
        "  output {}: {} … {}, summary.json",
        out.display(),
        frames::particle_name(0, args.format),
        frames::particle_name(args.frames, args.format)
    );
    if args.mesh {
        crate::say!(
            "  meshes {} … {} (radius {} Δx, cell {} Δx, iso {})",
            frames::mesh_name(0, args.mesh_format),
            frames::mesh_name(args.frames, args.mesh_format),
            surface.radius,
            surface.cell,
            surface.iso
        );
    }
}

/// The renderer of `--png`, its line of the plan printed first.
fn png_frames(
    args: &RunArgs,
    solver: &dyn Solver,
    geometry: &sph_core::scene::SceneGeometry,
    surface: &SurfaceParams,
) -> Result<Option<PngFrames>> {
    if !args.png {
        return Ok(None);
    }
    crate::say!(
        "  pictures {} … {} ({}x{}, {})",
        crate::png::png_name(0),
        crate::png::png_name(args.frames),
        args.png_size.0,
        args.png_size.1,
        match args.png_view {
            PngView::Particles => "particles",
            PngView::Surface => "surface",
        }
    );
    let pngs = PngFrames::new(
        solver.params(),
        geometry,
        args.png_size,
        args.png_view,
        surface,
    )?;
    Ok(Some(pngs))
}

/// The last lines: steps, times, files and the final state.
fn print_result(summary: &Summary, summary_path: &Path) {
    let d = &summary.diagnostics;
    crate::say!(
        "{}: {} steps in {:.2} s ({:.3e} particle·steps/s), frames {:.2} s (files {:.2} s, beside the steps); {} particle files and {}",
        if summary.interrupted { "interrupted" } else { "done" },
        summary.steps,
        summary.wall_s,
        summary.psps,
        summary.io_s,
        summary.write_s,
        summary.particle_files,
        summary_path.display()
    );
    crate::say!(
        "  final: v_max {:.3} m/s, density {:.1}/{:.1}/{:.1} kg/m³ (min/mean/max), {} outside the box, {:.1} neighbours",
        d.v_max,
        d.density_min,
        d.density_mean,
        d.density_max,
        d.outside_box,
        summary.mean_neighbours
    );
    if let Some(t) = summary.dfsph_totals() {
        crate::say!(
            "  dfsph: dt {:.3e}/{:.3e}/{:.3e} s (min/mean/max); iterations per step: divergence {:.1} (max {}), density {:.1} (max {}); density error {:.2e} mean, {:.2e} max; unconverged steps: {} density, {} divergence",
            t.dt_min,
            t.dt_mean,
            t.dt_max,
            t.divergence_iterations_mean,
            t.divergence_iterations_max,
            t.density_iterations_mean,
            t.density_iterations_max,
            t.density_error_mean,
            t.density_error_max,
            t.density_unconverged_steps,
            t.divergence_unconverged_steps
        );
    }
}

pub fn run(args: RunArgs) -> Result<()> {
    ensure!(
        args.fps.is_finite() && args.fps > 0.0,
        "--fps must be a positive number, got {}",
        args.fps
    );
    let (scene, derived) = load_scene_derived(
        &args.scene,
        args.particles,
        args.formulation,
        &args.solver,
        args.dt,
    )?;
    // Every count of the frames bounded before the folder is touched.
    let expected = Plan::new(&args, expected_clock(&scene.params, &derived))?;
    // And every moving obstacle kept in the box until the last frame (and one more step).
    let geometry = scene.geometry()?;
    let end = expected.frame_interval * (args.frames as f64 + 1.0);
    scene
        .check_motions(&geometry, end)
        .context("a moving obstacle leaves the box")?;
    let surface = args.surface.params()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| output::default_folder(&scene.name));
    // Held until the run returns (its Drop removes the lock file).
    let _lock = output::prepare(&out)?;
    let mut solver = backend::create(args.backend, &scene)
        .with_context(|| format!("cannot start the {} backend", args.backend.name()))?;
    // The solver's own clock (the same derivation, for the same particles) sets the frames.
    let plan = Plan::new(&args, solver.clock())?;
    print_plan(&args, &scene, solver.as_ref(), &plan, &out, &surface);
    let pngs = png_frames(&args, solver.as_ref(), &geometry, &surface)?;
    // Every check has passed and the solver runs: the earlier run's files go now, so that
    // the folder holds this run's only.
    output::remove_earlier(&out)?;
    if output::write_boundary(&out, &scene, &geometry)? {
        crate::say!("  wrote {}", out.join(output::BOUNDARY_NAME).display());
    }
    let moving = output::MovingBoundary::of(&scene, &geometry);
    if moving.is_some() {
        crate::say!(
            "  moving obstacles: {} … {}, one per frame",
            output::boundary_frame_name(0),
            output::boundary_frame_name(args.frames)
        );
    }

    let initial = solver.diagnostics()?;
    let setting = Setting {
        args: &args,
        scene_name: &scene.name,
        out: &out,
        surface: &surface,
        plan: &plan,
        moving: moving.as_ref(),
    };
    let recorded = FrameLoop::new(setting, solver.as_mut(), pngs).run()?;
    if args.format == ParticleFormat::Vtu {
        // Every frame written, whichever the last one was (an interrupted run's included).
        frames::write_collection(&out, recorded.written, plan.frame_interval)?;
    }
    // A Ctrl-C after the last frame's files changes nothing.
    let stopped = interrupt::interrupted() && recorded.written <= args.frames;
    let outcome = Outcome {
        initial,
        recorded,
        stopped,
    };
    let summary = Summary::new(&args, &scene, solver.as_mut(), &plan, outcome)?;
    let summary_path = summary.write(&out)?;
    print_result(&summary, &summary_path);
    if stopped {
        return Err(Interrupted(format!(
            "{} of {} particle files written, and summary.json (\"interrupted\": true) in {}",
            summary.particle_files,
            args.frames + 1,
            out.display()
        ))
        .into());
    }
    Ok(())
}
