//! summary.json: what `sph run` ran (scene, box, backend, parameters), how its frames fell on
//! the steps, what it wrote, what it took, and the measures of each frame.
//!
//! The frame log's `front_x` is [`measures::surge_front`] with the wall at `box.min[0]`: over
//! the particles of the fluid body (at least [`measures::BODY_NEIGHBOURS`] other particles
//! closer than h), the 99.5th percentile of x − box.min.x, in metres (0 when no particle
//! belongs to the body). Divided by the column width a it is Martin & Moyce's Z.
//!
//! A DFSPH run adds what its solves did ([`SolveRecord`]): per frame in the frame log's
//! `dfsph`, over the run in the top-level `dfsph.totals`, beside its settings.

use super::frame_loop::Recorded;
use super::{Plan, RunArgs};
use crate::backend::{pass_ms_per_step, Clock, Solver};
use crate::solve_stats::SolveRecord;
use anyhow::Result;
use glam::DVec3;
use serde::Serialize;
use sph_core::diagnostics::Diagnostics;
use sph_core::io::atomic_write;
use sph_core::measures;
use sph_core::reference::boundary::BodyForce;
use sph_core::reference::ParticleSnapshot;
use sph_core::scene::{FluidSide, Scene};
use sph_core::{DfsphParams, SimParams};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Measures of one written frame.
#[derive(Serialize)]
pub struct FrameRecord {
    frame: u32,
    /// \[s\]
    time_s: f64,
    /// Steps since the previous frame (0 for frame 0).
    steps: u64,
    /// DFSPH: what the steps since the previous frame did (absent for frame 0 and WCSPH).
    #[serde(skip_serializing_if = "Option::is_none")]
    dfsph: Option<SolveRecord>,
    /// \[J\]
    kinetic_energy: f64,
    /// Kinetic + potential + internal \[J\].
    total_energy: f64,
    /// Σ m v, x y z \[kg·m/s\].
    momentum: DVec3,
    /// \[m/s\]
    v_max: f32,
    /// \[kg/m³\]
    density_max: f32,
    /// Surge front \[m\]: the 99.5th percentile of x − box.min.x over the fluid body, the
    /// particles with at least 5 others closer than h (`sph_core::measures::surge_front`,
    /// VALIDATION.md's measure; spray and the farthest 0.5% left out).
    front_x: f32,
    /// Highest y − box_min.y over the fluid body (`sph_core::measures::fluid_height`) \[m\].
    height: f32,
    /// The force of the fluid on each mesh obstacle, in the scene's order (absent without).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    obstacle_forces: Vec<ForceRecord>,
}

/// The force of the fluid on one obstacle \[N\], x y z.
#[derive(Serialize)]
pub struct ForceRecord {
    pressure_n: [f64; 3],
    friction_n: [f64; 3],
    total_n: [f64; 3],
}

impl From<&BodyForce> for ForceRecord {
    fn from(f: &BodyForce) -> Self {
        Self {
            pressure_n: f.pressure.to_array(),
            friction_n: f.friction.to_array(),
            total_n: f.total().to_array(),
        }
    }
}

/// One mesh obstacle as run.
#[derive(Serialize)]
pub struct ObstacleRecord {
    /// The mesh file as the scene names it (or the name given from code).
    mesh: String,
    /// "outside" (a body in the fluid) or "inside" (a container).
    fluid: &'static str,
    /// Its boundary particles.
    boundary_particles: usize,
    /// How it moves (absent for a static one): the scene's `[obstacle.motion]`, its `kind`
    /// and values.
    #[serde(skip_serializing_if = "Option::is_none")]
    motion: Option<sph_core::geometry::Motion>,
    /// The file its surface is in: `boundary.obj` (static) or `boundary_NNNN.obj` (moving,
    /// one per frame, at the frame's time).
    surface_file: &'static str,
}

impl FrameRecord {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        frame: u32,
        time_s: f64,
        steps: u64,
        dfsph: Option<SolveRecord>,
        snap: &ParticleSnapshot,
        d: &Diagnostics,
        p: &SimParams,
        forces: &[BodyForce],
    ) -> Self {
        Self {
            frame,
            time_s,
            steps,
            dfsph,
            kinetic_energy: d.kinetic_energy,
            total_energy: d.total_energy(),
            momentum: d.momentum,
            v_max: d.v_max,
            density_max: d.density_max,
            front_x: measures::surge_front(&snap.pos, &snap.neighbours, p.box_min.x),
            height: measures::fluid_height(&snap.pos, &snap.neighbours, p.box_min.y),
            obstacle_forces: forces.iter().map(ForceRecord::from).collect(),
        }
    }
}

/// The box that holds the fluid: its lower and upper corners, x y z \[m\].
#[derive(Serialize)]
pub struct BoxRecord {
    /// \[m\]
    min: [f32; 3],
    /// \[m\]
    max: [f32; 3],
}

/// A DFSPH run's settings and what its steps did over the run.
#[derive(Serialize)]
pub struct DfsphRecord {
    /// `[params.dfsph]` as run.
    settings: DfsphParams,
    /// The longest step any step may take: dt_max capped by the viscous and force limits \[s\].
    dt_cap: f32,
    /// Over every step of the run (`null` before the first step).
    totals: Option<SolveRecord>,
}

/// What summary.json holds.
#[derive(Serialize)]
pub struct Summary<'a> {
    scene: &'a str,
    scene_source: &'a str,
    description: &'a str,
    /// The box's corners \[m\]; the walls the particles are kept within.
    #[serde(rename = "box")]
    box_: BoxRecord,
    backend: &'a str,
    adapter: &'a str,
    /// The pressure solver: "wcsph" or "dfsph".
    solver: &'static str,
    formulation: &'static str,
    /// The scene's particle count, as run (after --particles).
    particles: usize,
    /// \[m\]
    h: f32,
    /// The particles' lattice spacing Δx, the unit of the surface settings (`sph mesh` takes
    /// it from here for XYZ frames, which hold positions only) \[m\].
    spacing: f32,
    /// \[kg\]
    mass: f32,
    /// \[kg/m³\]
    rest_density: f32,
    /// \[m²/s²\]
    stiffness: f32,
    /// \[m/s\]
    sound_speed: f32,
    /// \[Pa·s\]
    viscosity: f32,
    /// x y z \[m/s²\]
    gravity: [f32; 3],
    /// The time step \[s\]: WCSPH's fixed one; DFSPH's mean over the run (steps vary: `dfsph`).
    dt: f32,
    dt_given: bool,
    pub steps: u64,
    /// WCSPH: steps per frame; `null` for DFSPH (the frame log's `steps` per frame).
    steps_per_frame: Option<u64>,
    /// Frames simulated and written after the initial state.
    frames: u32,
    /// Frames asked for (`--frames`); more than `frames` only when interrupted.
    frames_planned: u32,
    /// True when Ctrl-C stopped the run: `steps` and the final diagnostics may then lie past
    /// the last written frame, within its interval.
    pub interrupted: bool,
    /// Particle files written (frames + 1).
    pub particle_files: u32,
    particle_format: &'static str,
    /// Surface meshes written (frames + 1 with --mesh, else 0).
    mesh_files: u32,
    /// Their format, "obj" or "ply" (null without --mesh).
    mesh_format: Option<&'static str>,
    /// Wall time spent meshing, part of io_s \[s\].
    mesh_s: f64,
    /// Wall time the writer thread spent writing the particle and mesh files, while the
    /// solver stepped on (only the part it had to wait for is in io_s) \[s\].
    pub write_s: f64,
    fps: f64,
    /// Simulated time between frames \[s\]: steps_per_frame · dt for WCSPH, 1/fps for DFSPH.
    frame_interval_s: f64,
    /// \[s\]
    simulated_time_s: f64,
    /// Wall time spent stepping \[s\].
    pub wall_s: f64,
    /// Wall time spent on the frames: read-back, meshing, measures, pictures, and waiting
    /// for the writer thread \[s\].
    pub io_s: f64,
    /// particles · steps / wall_s.
    pub psps: f64,
    pub mean_neighbours: f64,
    /// Wall time per step of each pass \[ms\], over the first `passes_steps` steps.
    passes_ms_per_step: BTreeMap<String, f64>,
    /// Steps the pass times come from: all of them on the CPU; on the GPU the first frame's
    /// (timing splits a GPU step into a compute pass per stage, so later frames run untimed).
    passes_steps: u64,
    initial: Diagnostics,
    /// DFSPH: its settings and totals (absent for WCSPH).
    #[serde(skip_serializing_if = "Option::is_none")]
    dfsph: Option<DfsphRecord>,
    /// The mesh obstacles (absent without); their surfaces are in boundary.obj (static) and
    /// boundary_NNNN.obj (moving, per frame).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    obstacles: Vec<ObstacleRecord>,
    /// With obstacles: times a step carried a particle into one and the guard put it back
    /// on its surface.
    #[serde(skip_serializing_if = "Option::is_none")]
    obstacle_guard_corrections: Option<u64>,
    /// One record per particle file.
    frame_log: Vec<FrameRecord>,
    /// Final diagnostics.
    pub diagnostics: Diagnostics,
}

/// How the run went, beside the settings: what the solver says at the end and what the
/// frames recorded.
pub struct Outcome {
    pub initial: Diagnostics,
    pub recorded: Recorded,
    /// Whether Ctrl-C stopped the run before its last frame.
    pub stopped: bool,
}

impl<'a> Summary<'a> {
    /// The summary of a run that has ended (the solver is asked for its final state).
    pub fn new(
        args: &'a RunArgs,
        scene: &'a Scene,
        solver: &'a mut dyn Solver,
        plan: &Plan,
        outcome: Outcome,
    ) -> Result<Self> {
        let Outcome {
            initial,
            recorded: rec,
            stopped,
        } = outcome;
        let diagnostics = solver.diagnostics()?;
        let mean_neighbours = solver.mean_neighbours()?;
        let steps = solver.steps();
        let wall_s = rec.sim.as_secs_f64();
        let n = solver.len();
        let psps = if wall_s > 0.0 {
            n as f64 * steps as f64 / wall_s
        } else {
            0.0
        };
        let passes_steps = rec.timed_steps.unwrap_or(steps);
        let passes_ms_per_step =
            pass_ms_per_step(&rec.passes_before, solver.pass_times(), passes_steps)
                .into_iter()
                .collect();
        let solver: &'a dyn Solver = solver;
        let (p, d) = (solver.params(), solver.derived());
        let simulated_time_s = solver.time();
        let (dt, dfsph) = match plan.clock {
            Clock::Fixed { dt } => (dt, None),
            Clock::Adaptive { dt_max, .. } => {
                let totals = solver.solve_totals().and_then(|t| t.record());
                let record = DfsphRecord {
                    settings: p.dfsph,
                    dt_cap: dt_max,
                    totals,
                };
                (totals.map_or(0.0, |t| t.dt_mean as f32), Some(record))
            }
        };
        Ok(Self {
            scene: &scene.name,
            scene_source: &args.scene,
            description: &scene.description,
            box_: BoxRecord {
                min: p.box_min.to_array(),
                max: p.box_max.to_array(),
            },
            backend: solver.backend(),
            adapter: solver.adapter(),
            solver: p.solver.name(),
            formulation: p.formulation.name(),
            particles: n,
            h: p.h,
            spacing: p.spacing,
            mass: d.mass,
            rest_density: p.rest_density,
            stiffness: p.stiffness,
            sound_speed: d.sound_speed,
            viscosity: p.viscosity,
            gravity: p.gravity.to_array(),
            dt,
            dt_given: p.dt.is_some(),
            steps,
            steps_per_frame: plan.steps_per_frame,
            frames: rec.written.saturating_sub(1),
            frames_planned: args.frames,
            interrupted: stopped,
            particle_files: rec.written,
            particle_format: args.format.name(),
            mesh_files: if args.mesh { rec.written } else { 0 },
            mesh_format: args.mesh.then(|| args.mesh_format.name()),
            mesh_s: rec.mesh.as_secs_f64(),
            write_s: rec.write_busy.as_secs_f64(),
            fps: args.fps,
            frame_interval_s: plan.frame_interval,
            simulated_time_s,
            wall_s,
            io_s: rec.io.as_secs_f64(),
            psps,
            mean_neighbours,
            passes_ms_per_step,
            passes_steps,
            initial,
            dfsph,
            obstacles: scene
                .obstacles
                .iter()
                .zip(solver.boundary_counts())
                .map(|(o, count)| ObstacleRecord {
                    mesh: o.mesh.clone(),
                    fluid: match o.fluid {
                        FluidSide::Outside => "outside",
                        FluidSide::Inside => "inside",
                    },
                    boundary_particles: count,
                    motion: o.motion,
                    surface_file: if o.motion.is_some() {
                        "boundary_NNNN.obj"
                    } else {
                        super::output::BOUNDARY_NAME
                    },
                })
                .collect(),
            obstacle_guard_corrections: (!scene.obstacles.is_empty()).then(|| solver.kept_out()),
            frame_log: rec.frame_log,
            diagnostics,
        })
    }

    /// DFSPH: what the run's steps did.
    pub fn dfsph_totals(&self) -> Option<&SolveRecord> {
        self.dfsph.as_ref().and_then(|d| d.totals.as_ref())
    }

    /// Writes `dir/summary.json` atomically; returns its path.
    pub fn write(&self, dir: &Path) -> Result<PathBuf> {
        let path = dir.join("summary.json");
        atomic_write(&path, |w| {
            serde_json::to_writer_pretty(&mut *w, self)?;
            w.write_all(b"\n")
        })?;
        Ok(path)
    }
}
