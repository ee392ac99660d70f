//! The frames of `sph run`: step the solver to each frame's time in chunks (so that Ctrl-C
//! and the progress bar answer within a frame; an adaptive solver's steps are judged one by
//! one, [`super::solve_watch`]), read the particles back, check them, mesh and draw them where
//! asked, log their measures, and hand their files (and the moving obstacles' surfaces at
//! the frame's time) to the writer thread while the solver steps on.

use super::solve_watch::{SolveWatch, Verdict};
use super::summary::FrameRecord;
use super::{Plan, RunArgs};
use crate::backend::{fixed_steps, Clock, Solver};
use crate::frames;
use crate::interrupt::{catch_interrupts, interrupted};
use crate::png::PngFrames;
use crate::solve_stats::SolveStats;
use crate::writer_thread::WriterThread;
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use sph_core::reference::ParticleSnapshot;
use sph_core::surface::{Mesh, SurfaceParams};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What the frames took and wrote.
pub struct Recorded {
    /// Particle files written: frames 0 .. written − 1.
    pub written: u32,
    /// Wall time the writer thread spent writing, beside the steps.
    pub write_busy: Duration,
    /// One record per frame read back.
    pub frame_log: Vec<FrameRecord>,
    /// Wall time spent stepping.
    pub sim: Duration,
    /// Wall time spent on the frames (read-back, meshing, measures, pictures, waiting for
    /// the writer thread).
    pub io: Duration,
    /// Wall time spent meshing, part of `io`.
    pub mesh: Duration,
    /// The solver's pass times before the first step.
    pub passes_before: Vec<(String, Duration)>,
    /// Steps the pass times cover, where timing stopped after the first frame.
    pub timed_steps: Option<u64>,
}

/// A frame's meshes beside its particles, each with its file: the fluid's surface (with
/// `--mesh`) and the moving obstacles' surfaces with their file's comment.
struct FrameMeshes {
    mesh: Option<(PathBuf, Mesh)>,
    boundary: Option<(PathBuf, (Mesh, String))>,
}

/// What the frames are made of: the run's settings, fixed before the first frame.
pub struct Setting<'a> {
    pub args: &'a RunArgs,
    pub scene_name: &'a str,
    pub out: &'a Path,
    pub surface: &'a SurfaceParams,
    pub plan: &'a Plan,
    /// The moving obstacles, written per frame (`None` where none moves).
    pub moving: Option<&'a super::output::MovingBoundary>,
}

/// The frame loop's state.
pub struct FrameLoop<'a> {
    set: Setting<'a>,
    solver: &'a mut dyn Solver,
    pngs: Option<PngFrames>,
    bar: ProgressBar,
    rec: Recorded,
    /// Steps per chunk, from the pace of the last chunk ([`next_chunk`]).
    chunk: u64,
    /// The guards of an adaptive solver's steps.
    watch: Option<SolveWatch>,
    /// The adaptive steps since the last frame.
    frame_solve: SolveStats,
    /// Steps when the last frame was read.
    frame_start_steps: u64,
}

/// The wall time one chunk of steps aims at: the longest a Ctrl-C waits for the steps.
const CHUNK_WALL: Duration = Duration::from_millis(100);

/// The steps of the next chunk: as many as fit [`CHUNK_WALL`] at the pace of the last chunk
/// (`m` steps in `took`), at most twice as many as that one, at least 1.
fn next_chunk(m: u64, took: Duration) -> u64 {
    let per_step = took.as_secs_f64() / m as f64;
    let fit = if per_step > 0.0 {
        (CHUNK_WALL.as_secs_f64() / per_step) as u64
    } else {
        u64::MAX
    };
    fit.clamp(1, m.saturating_mul(2))
}

/// A bar on a terminal, in steps (fixed Δt) or simulated milliseconds (adaptive); nothing
/// where stderr is a file or a pipe.
fn progress_bar(plan: &Plan, frames: u32) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let (len, unit) = match plan.total_steps {
        Some(steps) => (steps, "steps"),
        None => (
            (plan.frame_interval * frames as f64 * 1e3).ceil() as u64,
            "ms simulated",
        ),
    };
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}  {{msg}}  eta {{eta}}"
        ))
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// Whether `solver` has reached the simulated time `until`.
fn reached(solver: &dyn Solver, until: f64) -> bool {
    match solver.clock() {
        Clock::Fixed { dt } => fixed_steps(solver.steps(), dt, 1, until) == 0,
        Clock::Adaptive { .. } => solver.time() >= until,
    }
}

/// The number of particles with a non-finite position, velocity or density.
fn non_finite(snap: &ParticleSnapshot) -> usize {
    snap.pos
        .iter()
        .zip(&snap.vel)
        .zip(&snap.density)
        .filter(|((x, v), r)| !(x.is_finite() && v.is_finite() && r.is_finite()))
        .count()
}

impl<'a> FrameLoop<'a> {
    pub fn new(set: Setting<'a>, solver: &'a mut dyn Solver, pngs: Option<PngFrames>) -> Self {
        let rec = Recorded {
            written: 0,
            write_busy: Duration::ZERO,
            // Grown as frames come: a large --frames reserves nothing up front.
            frame_log: Vec::with_capacity((set.args.frames as usize + 1).min(1024)),
            sim: Duration::ZERO,
            io: Duration::ZERO,
            mesh: Duration::ZERO,
            passes_before: solver.pass_times(),
            timed_steps: None,
        };
        let watch = match solver.clock() {
            Clock::Adaptive { .. } => Some(SolveWatch::new(solver.params().dfsph)),
            Clock::Fixed { .. } => None,
        };
        Self {
            bar: progress_bar(set.plan, set.args.frames),
            set,
            solver,
            pngs,
            rec,
            chunk: 1,
            watch,
            frame_solve: SolveStats::default(),
            frame_start_steps: 0,
        }
    }

    /// Frame 0 (the initial state) and `--frames` more, until done, an error or Ctrl-C.
    pub fn run(mut self) -> Result<Recorded> {
        catch_interrupts(
            "sph run",
            "stopping after the steps in flight, then writing summary.json",
        );
        let mut writer = WriterThread::new()?;
        for k in 0..=self.set.args.frames {
            if k > 0 && !self.advance(k)? {
                break;
            }
            self.frame(k, &mut writer)?;
        }
        let t = Instant::now();
        let files = writer.finish();
        self.rec.io += t.elapsed();
        self.bar.finish_and_clear();
        if let Some(e) = files.error {
            return Err(e);
        }
        self.rec.written = files.frames;
        self.rec.write_busy = files.busy;
        Ok(self.rec)
    }

    /// Steps to frame `k`'s time; false when Ctrl-C stopped it first. The steps go in
    /// chunks of about [`CHUNK_WALL`] each (sized from the last chunk's time per step), so
    /// that a Ctrl-C is seen within a fraction of a second however long a frame is. Pass
    /// timing stops after the first frame where it slows the steps.
    fn advance(&mut self, k: u32) -> Result<bool> {
        let until = k as f64 * self.set.plan.frame_interval;
        while !reached(self.solver, until) {
            if interrupted() {
                return Ok(false);
            }
            let (steps_before, time_before) = (self.solver.steps(), self.solver.time());
            let t = Instant::now();
            let done = self.solver.advance(self.chunk, until)?;
            let took = t.elapsed();
            self.rec.sim += took;
            if done.steps == 0 {
                bail!("the solver took no step toward t = {until} s at step {steps_before} (t = {time_before} s)");
            }
            self.chunk = next_chunk(done.steps, took);
            self.judge(steps_before, time_before, &done.dfsph)?;
            match self.set.plan.total_steps {
                Some(_) => self.bar.inc(done.steps),
                None => self.bar.set_position((self.solver.time() * 1e3) as u64),
            }
        }
        if self.rec.timed_steps.is_none() && self.solver.pass_timing_costs() {
            self.rec.timed_steps = Some(self.solver.steps());
            self.solver.stop_pass_timing();
        }
        Ok(true)
    }

    /// Runs the guards over the adaptive steps of one chunk, which began after step
    /// `steps_before` at time `time_before`, and counts them for the frame log.
    fn judge(
        &mut self,
        steps_before: u64,
        time_before: f64,
        steps: &[sph_core::reference::DfsphStep],
    ) -> Result<()> {
        let Some(watch) = self.watch.as_mut() else {
            return Ok(());
        };
        let p = self.solver.params().dfsph;
        let mut time = time_before;
        for (i, s) in steps.iter().enumerate() {
            time += s.dt as f64;
            self.frame_solve.add(s, &p);
            match watch.step(steps_before + 1 + i as u64, time, s) {
                Ok(Verdict::Fine) => {}
                Ok(Verdict::Stalled(text)) => self.bar.suspend(|| crate::warn!("{text}")),
                Err(e) => {
                    self.bar.abandon();
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// Reads frame `k` back, checks, meshes, draws and measures it, and hands its files to
    /// `writer`.
    fn frame(&mut self, k: u32, writer: &mut WriterThread) -> Result<()> {
        let t = Instant::now();
        let time = k as f64 * self.set.plan.frame_interval;
        let snap = self
            .solver
            .snapshot()
            .with_context(|| format!("cannot read back frame {k}"))?;
        let bad = non_finite(&snap);
        if bad > 0 {
            self.bar.abandon();
            bail!(
                "the simulation diverged: {bad} particles have non-finite values at frame {k} (t = {time:.4} s); try a smaller --dt"
            );
        }
        let mesh = self.mesh(k, &snap)?;
        // Where the solver's particles are: its time, which a fixed step may put a little
        // past the frame's.
        let boundary = self.set.moving.map(|m| {
            let path = self.set.out.join(super::output::boundary_frame_name(k));
            (path, m.at(self.solver.time()))
        });
        if let Some(pngs) = self.pngs.as_mut() {
            let path = self.set.out.join(crate::png::png_name(k));
            pngs.write(&path, &snap, self.solver.time())
                .with_context(|| format!("cannot render frame {k}"))?;
        }
        let d = self.solver.diagnostics()?;
        let forces = self.solver.obstacle_forces();
        let params = self.solver.params();
        let steps = self.solver.steps() - self.frame_start_steps;
        let solve = std::mem::take(&mut self.frame_solve).record();
        self.frame_start_steps = self.solver.steps();
        self.rec.frame_log.push(FrameRecord::new(
            k, time, steps, solve, &snap, &d, params, &forces,
        ));
        self.hand_over(k, time, snap, FrameMeshes { mesh, boundary }, writer)?;
        self.rec.io += t.elapsed();
        self.bar
            .set_message(format!("frame {k}/{}", self.set.args.frames));
        Ok(())
    }

    /// Frame `k`'s surface and its file, with `--mesh`.
    fn mesh(&mut self, k: u32, snap: &ParticleSnapshot) -> Result<Option<(PathBuf, Mesh)>> {
        if !self.set.args.mesh {
            return Ok(None);
        }
        let t = Instant::now();
        let mesh = self
            .solver
            .surface(snap, self.set.surface)
            .with_context(|| format!("cannot mesh frame {k}"))?;
        self.rec.mesh += t.elapsed();
        let path = self
            .set
            .out
            .join(frames::mesh_name(k, self.set.args.mesh_format));
        Ok(Some((path, mesh)))
    }

    /// The files go to disk while the solver steps on to the next frame.
    fn hand_over(
        &self,
        k: u32,
        time: f64,
        snap: ParticleSnapshot,
        FrameMeshes { mesh, boundary }: FrameMeshes,
        writer: &mut WriterThread,
    ) -> Result<()> {
        let p = self.solver.params();
        let notes = frames::FrameNotes {
            scene: self.set.scene_name.to_owned(),
            frame: k,
            time,
            backend: self.solver.backend(),
            formulation: p.formulation.name(),
            spacing: p.spacing,
            frame_interval: self.set.plan.frame_interval,
        };
        let path = self
            .set
            .out
            .join(frames::particle_name(k, self.set.args.format));
        let format = self.set.args.format;
        writer.write(move || {
            frames::write_particles(format, &path, &snap, &notes)?;
            if let Some((path, mesh)) = mesh {
                frames::write_frame_mesh(&path, &mesh, &notes)?;
            }
            if let Some((path, (mesh, comment))) = boundary {
                sph_core::io::write_obj_file(&path, &mesh, &[&comment])
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Ok(())
        })
    }
}
