//! The frames of `sph run`: step the solver to each frame in chunks (so that Ctrl-C and the
//! progress bar answer within a frame), read the particles back, check them, mesh and draw
//! them where asked, log their measures, and hand their files to the writer thread while the
//! solver steps on.

use super::summary::FrameRecord;
use super::{Plan, RunArgs};
use crate::backend::Solver;
use crate::frames;
use crate::interrupt::{catch_interrupts, interrupted};
use crate::png::PngFrames;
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

/// What the frames are made of: the run's settings, fixed before the first frame.
pub struct Setting<'a> {
    pub args: &'a RunArgs,
    pub scene_name: &'a str,
    pub out: &'a Path,
    pub surface: &'a SurfaceParams,
    pub plan: &'a Plan,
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

/// A bar on a terminal; nothing where stderr is a file or a pipe.
fn progress_bar(total_steps: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total_steps);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} steps  {msg}  eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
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
        Self {
            bar: progress_bar(set.plan.total_steps),
            set,
            solver,
            pngs,
            rec,
            chunk: 1,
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
            if k > 0 && !self.advance()? {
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

    /// Steps to the next frame; false when Ctrl-C stopped it first. The steps go in chunks
    /// of about [`CHUNK_WALL`] each (sized from the last chunk's time per step), so that a
    /// Ctrl-C is seen within a fraction of a second however long a frame is. Pass timing
    /// stops after the first frame where it slows the steps.
    fn advance(&mut self) -> Result<bool> {
        let mut left = self.set.plan.steps_per_frame;
        while left > 0 {
            if interrupted() {
                return Ok(false);
            }
            let m = left.min(self.chunk);
            let t = Instant::now();
            self.solver.step(m)?;
            let took = t.elapsed();
            self.rec.sim += took;
            self.chunk = next_chunk(m, took);
            self.bar.inc(m);
            left -= m;
        }
        if self.rec.timed_steps.is_none() && self.solver.pass_timing_costs() {
            self.rec.timed_steps = Some(self.solver.steps());
            self.solver.stop_pass_timing();
        }
        Ok(true)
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
        if let Some(pngs) = self.pngs.as_mut() {
            pngs.write(&self.set.out.join(crate::png::png_name(k)), &snap)
                .with_context(|| format!("cannot render frame {k}"))?;
        }
        let d = self.solver.diagnostics()?;
        let params = self.solver.params();
        self.rec
            .frame_log
            .push(FrameRecord::new(k, time, &snap, &d, params));
        self.hand_over(k, time, snap, mesh, writer)?;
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
        mesh: Option<(PathBuf, Mesh)>,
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
            Ok(())
        })
    }
}
