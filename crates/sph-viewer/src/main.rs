//! `sph-viewer`: the simulation live in a window, or one frame rendered headless to a PNG.

use anyhow::{anyhow, bail, Context as _, Result};
use clap::Parser;
use sph_core::surface::SurfaceParams;
use sph_viewer::app::{load_scene, run_window, WindowOptions};
use sph_viewer::frame_bench::{frame_loop, FrameView};
use sph_viewer::offscreen::{snapshot, snapshot_surface};
use sph_viewer::{ColorMode, Image, Renderer, Style};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{context, GpuContext, Pipelines, Simulation};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(
    name = "sph-viewer",
    version,
    about = "Watch the SPH simulation live, drawn from the GPU's own particle buffer",
    after_help = "Keys: space pause/resume, o export the surface mesh (output/000.obj, 001.obj, …), \
                  m surface / particles, r reset, 1-5 built-in scenes, +/- substeps per frame, \
                  c colour by speed/density, \
                  Esc quit. Mouse: left drag orbit, right drag (or shift + left) pan, wheel zoom.\n\
                  Without a display: --steps N --screenshot FILE.png renders one frame headless; \
                  --bench-frames N times the frame loop headless."
)]
struct Cli {
    /// A built-in scene (dam_break, still_water, drop, original) or a scene TOML file.
    #[arg(long, default_value = "dam_break")]
    scene: String,
    /// Rescale the scene to about this many particles.
    #[arg(long)]
    particles: Option<usize>,
    /// Time steps per frame (each of the scene's fixed Δt).
    #[arg(long, default_value_t = 20)]
    substeps: u32,
    /// Headless: run this many steps, then render one frame to --screenshot and exit.
    #[arg(long, requires = "screenshot")]
    steps: Option<u64>,
    /// Headless: write one rendered frame to this PNG file (no window).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Window or screenshot size in pixels, WxH.
    #[arg(long, default_value = "1280x720", value_parser = sph_viewer::parse_size)]
    size: (u32, u32),
    /// Quit the window after this many presented frames and print how many were presented.
    #[arg(long, conflicts_with = "screenshot")]
    frames: Option<u64>,
    /// Start the window paused (space resumes): frames are then drawing only.
    #[arg(long, conflicts_with = "screenshot")]
    paused: bool,
    /// Colour the particles by speed or density (`c` toggles in the window).
    #[arg(long, default_value = "speed", value_parser = parse_color)]
    color: ColorMode,
    /// Folder of the `o` key's meshes.
    #[arg(long, default_value = "output")]
    out: PathBuf,
    /// Show the fluid's surface mesh, made on the GPU each frame, instead of the particles
    /// (`m` toggles in the window).
    #[arg(long)]
    surface: bool,
    /// Headless: time this many frames of the viewer's loop (--substeps steps, then the
    /// picture, into an offscreen target of --size), then drawing alone and steps alone, and
    /// print frames a second.
    #[arg(long, conflicts_with_all = ["screenshot", "frames"])]
    bench_frames: Option<u64>,
}

fn parse_color(s: &str) -> Result<ColorMode, String> {
    match s {
        "speed" => Ok(ColorMode::Speed),
        "density" => Ok(ColorMode::Density),
        _ => Err(format!("{s:?}: expected speed or density")),
    }
}

/// Steps per submission in the headless run: enough to keep the GPU busy, few enough that
/// one submission never takes long on a software adapter.
const HEADLESS_CHUNK: u64 = 100;

fn screenshot(cli: &Cli, path: &Path) -> Result<()> {
    let scene = load_scene(&cli.scene, cli.particles)?;
    let gpu = context::create_headless().map_err(|e| {
        anyhow!(
            "{e}; --screenshot renders without a window but needs an adapter; \
             `sph run --backend cpu` simulates with none"
        )
    })?;
    println!("sph-viewer: adapter {}", context::describe(&gpu.info));
    Renderer::check_adapter(&gpu.adapter)?;
    let pipelines = Pipelines::new(&gpu.device)?;
    let mut sim = Simulation::new(&gpu.device, &pipelines, &scene)
        .with_context(|| format!("scene {}", scene.name))?;
    println!(
        "sph-viewer: scene {}: {} particles, dt {:.3e} s",
        scene.name,
        sim.len(),
        sim.derived().dt
    );
    run_steps(&gpu, &mut sim, cli.steps.unwrap_or(0))?;
    let (w, h) = cli.size;
    let image = if cli.surface {
        surface_picture(&gpu, &pipelines, &sim, w, h)?
    } else {
        let mut style = Style::for_simulation(&sim);
        style.color_mode = cli.color;
        snapshot(&gpu.device, &gpu.queue, &sim, w, h, None, Some(&style))?
    };
    image.save_png(path)?;
    println!("sph-viewer: wrote {} ({w}x{h})", path.display());
    Ok(())
}

/// Steps `sim` `steps` times, [`HEADLESS_CHUNK`] steps per submission.
fn run_steps(gpu: &GpuContext, sim: &mut Simulation, steps: u64) -> Result<()> {
    let t = Instant::now();
    let mut done = 0;
    while done < steps {
        let n = HEADLESS_CHUNK.min(steps - done);
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        sim.step(&mut enc, n as u32);
        gpu.queue.submit([enc.finish()]);
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .context("waiting for the steps")?;
        done += n;
    }
    println!(
        "sph-viewer: {steps} steps, t = {:.4} s simulated ({:.2} s)",
        sim.time(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The surface of `sim`, meshed on the GPU with the default settings, as a `w` × `h` picture.
fn surface_picture(
    gpu: &GpuContext,
    pipelines: &Pipelines,
    sim: &Simulation,
    w: u32,
    h: u32,
) -> Result<Image> {
    let mut mesher = GpuSurface::new(&gpu.device, &SurfacePipelines::new(&gpu.device, pipelines)?);
    let params = SurfaceParams::default();
    let image = snapshot_surface(
        &gpu.device,
        &gpu.queue,
        sim,
        &mut mesher,
        &params,
        w,
        h,
        None,
    )?;
    let stats = mesher.last_stats();
    println!(
        "sph-viewer: surface of {} triangles",
        stats.map_or(0, |s| s.triangles)
    );
    Ok(image)
}

/// `--bench-frames`: the frame loop headless, timed three ways.
fn bench_frames(cli: &Cli, frames: u64) -> Result<()> {
    if frames == 0 {
        bail!("--bench-frames must be at least 1");
    }
    let scene = load_scene(&cli.scene, cli.particles)?;
    let gpu = context::create_headless()?;
    Renderer::check_adapter(&gpu.adapter)?;
    let pipelines = Pipelines::new(&gpu.device)?;
    let mut sim = Simulation::new(&gpu.device, &pipelines, &scene)
        .with_context(|| format!("scene {}", scene.name))?;
    let mut mesher = cli
        .surface
        .then(|| SurfacePipelines::new(&gpu.device, &pipelines))
        .transpose()?
        .map(|p| GpuSurface::new(&gpu.device, &p));
    let view = if cli.surface {
        FrameView::Surface
    } else {
        FrameView::Particles
    };
    let t = frame_loop(
        &gpu.device,
        &gpu.queue,
        &mut sim,
        mesher.as_mut(),
        view,
        frames,
        (frames / 10).clamp(1, 10),
        cli.substeps,
        cli.size,
    )?;
    let (w, h) = cli.size;
    println!("sph-viewer: adapter {}", context::describe(&gpu.info));
    println!(
        "sph-viewer: {} of {}, {} particles, {w}x{h}, {} steps a frame, early depth {}{}",
        if cli.surface { "surface" } else { "particles" },
        scene.name,
        sim.len(),
        t.substeps,
        if t.early_depth { "on" } else { "off" },
        if cli.surface {
            format!(", {} triangles", t.triangles)
        } else {
            String::new()
        }
    );
    println!("loop            frames   ms/frame       fps");
    for (name, l) in [
        ("steps + draw", t.live),
        ("draw alone", t.draw),
        ("steps alone", t.step),
    ] {
        println!(
            "{name:<14} {:>7} {:>10.3} {:>9.1}",
            l.frames,
            l.ms(),
            l.fps()
        );
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    if cli.substeps == 0 {
        bail!("--substeps must be at least 1");
    }
    if let Some(frames) = cli.bench_frames {
        return bench_frames(&cli, frames);
    }
    if let Some(path) = &cli.screenshot {
        return screenshot(&cli, path);
    }
    run_window(WindowOptions {
        scene: cli.scene,
        particles: cli.particles,
        substeps: cli.substeps,
        size: cli.size,
        frames: cli.frames,
        paused: cli.paused,
        out_dir: cli.out,
        color_mode: cli.color,
        surface: cli.surface,
    })
}

fn main() -> ExitCode {
    sph_wgpu::context::quiet_device_select();
    // wgpu probes every backend; EGL's failure to load a DRI driver on a machine that renders
    // with Vulkan is noise, so it is silenced unless RUST_LOG asks for it.
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("warn,wgpu_hal::gles::egl=off"),
    )
    .init();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let mut text = String::new();
            for cause in e.chain() {
                let c = cause.to_string();
                if !text.contains(&c) {
                    if !text.is_empty() {
                        text.push_str(": ");
                    }
                    text.push_str(&c);
                }
            }
            eprintln!("sph-viewer: error: {text}");
            ExitCode::FAILURE
        }
    }
}
