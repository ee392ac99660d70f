//! `sph run`: simulate a scene, write one particle file per frame and a summary.

use crate::backend::{self, BackendKind};
use crate::frames::{self, MeshFormat, ParticleFormat};
use crate::mesh::SurfaceArgs;
use crate::writer::FrameWriter;
use anyhow::{bail, ensure, Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use sph_core::diagnostics::Diagnostics;
use sph_core::io::atomic_write;
use sph_core::measures;
use sph_core::reference::ParticleSnapshot;
use sph_core::scene::Scene;
use sph_core::{Formulation, SimParams};
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;
use std::time::{Duration, Instant};

/// Set by the first Ctrl-C (SIGINT) during `sph run`.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Ctrl-C stops a run between two chunks of steps: the frames written so far stay, no file is
/// left half-written (or as a temporary), and summary.json says where the run stopped. A second
/// Ctrl-C ends the process at once, the old way.
fn catch_interrupts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let installed = ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                eprintln!("\nsph run: interrupted again, quitting now");
                std::process::exit(130);
            }
            eprintln!(
                "\nsph run: interrupted: stopping after the steps in flight, then writing summary.json (Ctrl-C again to quit now)"
            );
        });
        if let Err(e) = installed {
            eprintln!("note: Ctrl-C will end the run without a summary ({e})");
        }
    });
}

fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// The run stopped on Ctrl-C after writing `files` particle files and its summary (the
/// process then exits with status 130).
#[derive(Debug)]
pub struct Interrupted {
    pub files: u32,
    pub planned: u32,
    pub out: PathBuf,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "interrupted: {} of {} particle files written, and summary.json (\"interrupted\": true) in {}",
            self.files,
            self.planned,
            self.out.display()
        )
    }
}

impl std::error::Error for Interrupted {}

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
    #[arg(long, default_value_t = 60)]
    pub frames: u32,
    /// Frames per simulated second: each frame advances round((1/fps)/dt) steps.
    #[arg(long, default_value_t = 60.0)]
    pub fps: f64,
    /// Output folder [default: output/SCENE, SCENE the scene's name].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Which solver computes the run.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendKind,
    /// Time step in seconds, instead of the one chosen from the stability limits (a step past
    /// those limits is refused).
    #[arg(long)]
    pub dt: Option<f32>,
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

/// Loads a scene and applies `--particles`, `--formulation` and `--dt` (in that order, so
/// that a given dt is used as given).
pub fn load_scene(
    name: &str,
    particles: Option<usize>,
    formulation: Option<FormulationArg>,
    dt: Option<f32>,
) -> Result<Scene> {
    let mut scene = Scene::load(name).with_context(|| format!("cannot load scene '{name}'"))?;
    if let Some(n) = particles {
        ensure!(n > 0, "--particles must be at least 1");
        scene = scene.with_particles(n);
    }
    if let Some(f) = formulation {
        scene.params.formulation = f.into();
    }
    if let Some(dt) = dt {
        scene.params.dt = Some(dt);
    }
    // Scene::particles checks the parameters too (a bad dt may be refused there already).
    let invalid = || match dt {
        Some(dt) => format!("scene '{name}' with --dt {dt} is not valid"),
        None => format!("scene '{name}' is not valid"),
    };
    let initial = scene.particles().with_context(invalid)?;
    scene.derive(&initial).with_context(invalid)?;
    Ok(scene)
}

/// Creates the output folder and checks a file can be written and removed in it.
fn prepare_output(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    let probe = dir.join(format!(".sph-write-probe-{}", std::process::id()));
    std::fs::write(&probe, b"probe")
        .with_context(|| format!("output folder {} is not writable", dir.display()))?;
    std::fs::remove_file(&probe).with_context(|| {
        format!(
            "cannot remove the probe file {} in the output folder",
            probe.display()
        )
    })?;
    // Half-written files of a run that was killed (or stopped by a second Ctrl-C) in this
    // folder: nobody can finish them, so they go.
    let stale = sph_core::io::stale_temporaries(dir);
    for path in &stale {
        std::fs::remove_file(path)
            .with_context(|| format!("cannot remove the stale temporary {}", path.display()))?;
    }
    if !stale.is_empty() {
        println!(
            "  removed {} temporary files left in {} by a run that was killed mid-write",
            stale.len(),
            dir.display()
        );
    }
    Ok(())
}

fn frame_name(k: u32, format: ParticleFormat) -> String {
    frames::particle_name(k, format)
}

/// A scene name as a folder name: anything but letters, digits, `-` and `_` becomes `_`.
fn folder_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "scene".into()
    } else {
        s
    }
}

/// Measures of one written frame.
#[derive(Serialize)]
struct FrameRecord {
    frame: u32,
    /// \[s\]
    time_s: f64,
    /// \[J\]
    kinetic_energy: f64,
    /// Kinetic + potential + internal \[J\].
    total_energy: f64,
    /// \[m/s\]
    v_max: f32,
    /// \[kg/m³\]
    density_max: f32,
    /// Surge front: how far the fluid body reaches from the wall at box_min.x
    /// (`sph_core::measures::surge_front`, VALIDATION.md's measure, sprays left out) \[m\].
    front_x: f32,
    /// Highest y − box_min.y over the fluid body (`sph_core::measures::fluid_height`) \[m\].
    height: f32,
}

impl FrameRecord {
    fn new(
        frame: u32,
        time_s: f64,
        snap: &ParticleSnapshot,
        d: &Diagnostics,
        p: &SimParams,
    ) -> Self {
        Self {
            frame,
            time_s,
            kinetic_energy: d.kinetic_energy,
            total_energy: d.total_energy(),
            v_max: d.v_max,
            density_max: d.density_max,
            front_x: measures::surge_front(&snap.pos, &snap.neighbours, p.box_min.x),
            height: measures::fluid_height(&snap.pos, &snap.neighbours, p.box_min.y),
        }
    }
}

/// What summary.json holds.
#[derive(Serialize)]
struct Summary<'a> {
    scene: &'a str,
    scene_source: &'a str,
    description: &'a str,
    backend: &'a str,
    adapter: &'a str,
    formulation: &'static str,
    particles: usize,
    /// \[m\]
    h: f32,
    /// \[m\]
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
    /// \[s\]
    dt: f32,
    dt_given: bool,
    steps: u64,
    steps_per_frame: u64,
    /// Frames simulated and written after the initial state.
    frames: u32,
    /// Frames asked for (`--frames`); more than `frames` only when interrupted.
    frames_planned: u32,
    /// True when Ctrl-C stopped the run: `steps` and the final diagnostics may then lie past
    /// the last written frame, within its interval.
    interrupted: bool,
    /// Particle files written (frames + 1).
    particle_files: u32,
    particle_format: &'static str,
    /// Surface meshes written (frames + 1 with --mesh, else 0).
    mesh_files: u32,
    /// Their format, "obj" or "ply" (null without --mesh).
    mesh_format: Option<&'static str>,
    /// Wall time spent meshing, part of io_s \[s\].
    mesh_s: f64,
    /// Wall time the writer thread spent writing the particle and mesh files, while the
    /// solver stepped on (only the part it had to wait for is in io_s) \[s\].
    write_s: f64,
    fps: f64,
    /// Simulated time between frames: steps_per_frame · dt \[s\].
    frame_interval_s: f64,
    /// \[s\]
    simulated_time_s: f64,
    /// Wall time spent stepping \[s\].
    wall_s: f64,
    /// Wall time spent on the frames: read-back, meshing, measures, pictures, and waiting
    /// for the writer thread \[s\].
    io_s: f64,
    /// particles · steps / wall_s.
    psps: f64,
    mean_neighbours: f64,
    /// Wall time per step of each pass \[ms\], over the first `passes_steps` steps.
    passes_ms_per_step: BTreeMap<String, f64>,
    /// Steps the pass times come from: all of them on the CPU; on the GPU the first frame's
    /// (timing splits a GPU step into a compute pass per stage, so later frames run untimed).
    passes_steps: u64,
    initial: Diagnostics,
    /// One record per particle file.
    frame_log: Vec<FrameRecord>,
    /// Final diagnostics.
    diagnostics: Diagnostics,
}

pub fn run(args: RunArgs) -> Result<()> {
    ensure!(
        args.fps.is_finite() && args.fps > 0.0,
        "--fps must be a positive number, got {}",
        args.fps
    );
    let scene = load_scene(&args.scene, args.particles, args.formulation, args.dt)?;
    let surface = args.surface.params()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("output").join(folder_name(&scene.name)));
    prepare_output(&out)?;

    let mut solver = backend::create(args.backend, &scene)
        .with_context(|| format!("cannot start the {} backend", args.backend.name()))?;
    let dt = solver.derived().dt;
    let steps_per_frame = ((1.0 / args.fps) / dt as f64).round().max(1.0) as u64;
    let frame_interval = steps_per_frame as f64 * dt as f64;
    let total_steps = steps_per_frame * args.frames as u64;
    let p = *solver.params();
    let d = *solver.derived();
    let n = solver.len();

    println!(
        "sph run: scene {} ({}){}",
        scene.name,
        scene.description,
        if scene.name != args.scene {
            format!(" from {}", args.scene)
        } else {
            String::new()
        }
    );
    println!(
        "  {n} particles, spacing {} m, h {} m, mass {:.4e} kg, formulation {}",
        p.spacing,
        p.h,
        d.mass,
        p.formulation.name()
    );
    let (limit, which) = d.limits.tightest();
    println!(
        "  dt {:.4e} s ({}; {which} limit {limit:.4e} s), sound speed {:.2} m/s",
        dt,
        if p.dt.is_some() { "given" } else { "chosen" },
        d.sound_speed
    );
    println!(
        "  {} frames at {} fps: {steps_per_frame} steps per frame, {total_steps} steps, {:.4} s simulated",
        args.frames,
        args.fps,
        frame_interval * args.frames as f64
    );
    println!("  backend {}: {}", solver.backend(), solver.adapter());
    println!(
        "  output {}: {} … {}, summary.json",
        out.display(),
        frame_name(0, args.format),
        frame_name(args.frames, args.format)
    );
    if args.mesh {
        println!(
            "  meshes {} … {} (radius {} Δx, cell {} Δx, iso {})",
            frames::mesh_name(0, args.mesh_format),
            frames::mesh_name(args.frames, args.mesh_format),
            surface.radius,
            surface.cell,
            surface.iso
        );
    }
    let mut pngs = if args.png {
        println!(
            "  pictures {} … {} ({}x{}, {})",
            crate::png::png_name(0),
            crate::png::png_name(args.frames),
            args.png_size.0,
            args.png_size.1,
            match args.png_view {
                crate::png::PngView::Particles => "particles",
                crate::png::PngView::Surface => "surface",
            }
        );
        Some(crate::png::PngFrames::new(
            &p,
            args.png_size,
            args.png_view,
            &surface,
        )?)
    } else {
        None
    };
    std::io::stdout().flush().ok();

    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(total_steps);
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} steps  {msg}  eta {eta}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        bar
    } else {
        ProgressBar::hidden()
    };

    let initial = solver.diagnostics()?;
    let mut frame_log = Vec::with_capacity(args.frames as usize + 1);
    let backend_name = solver.backend();
    let comments = |k: u32, time: f64| {
        vec![
            format!("scene {}", scene.name),
            format!("frame {k}"),
            format!("time {time} s"),
            format!("backend {backend_name}"),
            format!("formulation {}", p.formulation.name()),
            format!("spacing {} m", p.spacing),
        ]
    };
    let mut io_time = Duration::ZERO;
    let mut mesh_time = Duration::ZERO;
    let mut sim_time = Duration::ZERO;
    let passes_before = solver.pass_times();
    let mut timed_steps: Option<u64> = None;
    let chunk = steps_per_frame.div_ceil(20);
    catch_interrupts();
    let mut writer = FrameWriter::new()?;
    'frames: for k in 0..=args.frames {
        if k > 0 {
            let mut left = steps_per_frame;
            while left > 0 {
                if interrupted() {
                    break 'frames;
                }
                let m = left.min(chunk);
                let t = Instant::now();
                solver.step(m)?;
                sim_time += t.elapsed();
                bar.inc(m);
                left -= m;
            }
            if timed_steps.is_none() && solver.pass_timing_costs() {
                timed_steps = Some(solver.steps());
                solver.stop_pass_timing();
            }
        }
        let t = Instant::now();
        let snap = solver
            .snapshot()
            .with_context(|| format!("cannot read back frame {k}"))?;
        let bad = snap
            .pos
            .iter()
            .zip(&snap.vel)
            .zip(&snap.density)
            .filter(|((x, v), r)| !(x.is_finite() && v.is_finite() && r.is_finite()))
            .count();
        if bad > 0 {
            bar.abandon();
            bail!(
                "the simulation diverged: {bad} particles have non-finite values at frame {k} (t = {:.4} s); try a smaller --dt",
                k as f64 * frame_interval
            );
        }
        let mesh = if args.mesh {
            let tm = Instant::now();
            let mesh = solver
                .surface(&snap, &surface)
                .with_context(|| format!("cannot mesh frame {k}"))?;
            mesh_time += tm.elapsed();
            Some((out.join(frames::mesh_name(k, args.mesh_format)), mesh))
        } else {
            None
        };
        if let Some(pngs) = pngs.as_mut() {
            pngs.write(&out.join(crate::png::png_name(k)), &snap)
                .with_context(|| format!("cannot render frame {k}"))?;
        }
        let d = solver.diagnostics()?;
        frame_log.push(FrameRecord::new(
            k,
            k as f64 * frame_interval,
            &snap,
            &d,
            &p,
        ));
        // The files go to disk while the solver steps on to the next frame.
        let path = out.join(frame_name(k, args.format));
        let c = comments(k, k as f64 * frame_interval);
        let format = args.format;
        writer.write(move || {
            let c: Vec<&str> = c.iter().map(String::as_str).collect();
            frames::write_particles(format, &path, &snap, &c)?;
            if let Some((path, mesh)) = mesh {
                crate::mesh::write_mesh(&path, &mesh, &c)?;
            }
            Ok(())
        })?;
        io_time += t.elapsed();
        bar.set_message(format!("frame {k}/{}", args.frames));
    }
    let t = Instant::now();
    let files = writer.finish();
    io_time += t.elapsed();
    bar.finish_and_clear();
    if let Some(e) = files.error {
        return Err(e);
    }
    // Particle files written: frames 0 .. written - 1.
    let written = files.frames;
    // A Ctrl-C after the last frame's files changes nothing.
    let stopped = interrupted() && written <= args.frames;

    let diagnostics = solver.diagnostics()?;
    let mean_neighbours = solver.mean_neighbours()?;
    let steps = solver.steps();
    let wall_s = sim_time.as_secs_f64();
    let psps = if wall_s > 0.0 {
        n as f64 * steps as f64 / wall_s
    } else {
        0.0
    };
    let passes_steps = timed_steps.unwrap_or(steps);
    let passes_ms_per_step = solver
        .pass_times()
        .into_iter()
        .zip(passes_before)
        .map(|((name, after), (_, before))| {
            let ms = (after - before).as_secs_f64() * 1e3 / passes_steps.max(1) as f64;
            (name, ms)
        })
        .collect();
    let summary = Summary {
        scene: &scene.name,
        scene_source: &args.scene,
        description: &scene.description,
        backend: solver.backend(),
        adapter: solver.adapter(),
        formulation: p.formulation.name(),
        particles: n,
        h: p.h,
        spacing: p.spacing,
        mass: d.mass,
        rest_density: p.rest_density,
        stiffness: p.stiffness,
        sound_speed: d.sound_speed,
        viscosity: p.viscosity,
        dt,
        dt_given: p.dt.is_some(),
        steps,
        steps_per_frame,
        frames: written.saturating_sub(1),
        frames_planned: args.frames,
        interrupted: stopped,
        particle_files: written,
        particle_format: args.format.name(),
        mesh_files: if args.mesh { written } else { 0 },
        mesh_format: args.mesh.then(|| args.mesh_format.name()),
        mesh_s: mesh_time.as_secs_f64(),
        write_s: files.busy.as_secs_f64(),
        fps: args.fps,
        frame_interval_s: frame_interval,
        simulated_time_s: steps as f64 * dt as f64,
        wall_s,
        io_s: io_time.as_secs_f64(),
        psps,
        mean_neighbours,
        passes_ms_per_step,
        passes_steps,
        initial,
        frame_log,
        diagnostics,
    };
    let summary_path = out.join("summary.json");
    atomic_write(&summary_path, |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        w.write_all(b"\n")
    })?;

    println!(
        "{}: {steps} steps in {wall_s:.2} s ({psps:.3e} particle·steps/s), frames {:.2} s (files {:.2} s, beside the steps); {written} particle files and {}",
        if stopped { "interrupted" } else { "done" },
        io_time.as_secs_f64(),
        files.busy.as_secs_f64(),
        summary_path.display()
    );
    println!(
        "  final: v_max {:.3} m/s, density {:.1}/{:.1}/{:.1} kg/m³ (min/mean/max), {} outside the box, {:.1} neighbours",
        diagnostics.v_max,
        diagnostics.density_min,
        diagnostics.density_mean,
        diagnostics.density_max,
        diagnostics.outside_box,
        mean_neighbours
    );
    let stale = stale_frames(&out, args.frames);
    if stale > 0 {
        println!(
            "  note: {} holds {stale} particles_*.ply files past frame {} from an earlier run",
            out.display(),
            args.frames
        );
    }
    if stopped {
        return Err(Interrupted {
            files: written,
            planned: args.frames + 1,
            out,
        }
        .into());
    }
    Ok(())
}

/// Particle files numbered past `last` (left by an earlier, longer run).
fn stale_frames(dir: &Path, last: u32) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name();
            let name = name.to_string_lossy();
            name.strip_prefix("particles_")
                .and_then(|s| s.strip_suffix(".ply"))
                .and_then(|s| s.parse::<u32>().ok())
                .is_some_and(|k| k > last)
        })
        .count()
}
