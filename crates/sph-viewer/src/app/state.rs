//! What the open window holds and does: each frame steps the simulation inside the frame's own
//! command buffer and draws it, as particles or as its surface mesh made on the GPU; the keys
//! and the mouse steer it.

use super::gpu::Gpu;
use super::{console, load_scene, no_display_help, WindowOptions, MAX_SUBSTEPS};
use crate::camera::OrbitCamera;
use crate::export::export_surface;
use crate::obstacles::{ObstacleMeshes, Opacity};
use crate::renderer::{
    depth_view, Content, ObstacleBinding, ParticleBinding, Renderer, SurfaceBinding,
};
use crate::style::Style;
use crate::view::ViewUniforms;
use anyhow::{anyhow, bail, Context as _, Result};
use sph_core::scene::{Scene, BUILTIN_NAMES};
use sph_core::surface::SurfaceParams;
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{Pipelines, Simulation};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{Key, NamedKey};
use winit::window::Window;

/// The keys and the mouse, as printed when the window opens.
const CONTROLS: &str = "controls: space pause/resume, m surface/particles, o export surface, r reset, 1-8 scenes, +/- substeps, \
     c colour by speed/density, left drag orbit, right drag (or shift) pan, wheel zoom, Esc quit";

/// The buttons held and where the cursor was last.
#[derive(Default)]
struct Mouse {
    position: Option<(f64, f64)>,
    orbiting: bool,
    panning: bool,
    shift: bool,
}

/// Frames per second, measured over half a second at least.
struct Fps {
    since: Instant,
    frames: u32,
    value: f64,
}

impl Fps {
    fn new() -> Self {
        Self {
            since: Instant::now(),
            frames: 0,
            value: 0.0,
        }
    }

    /// Counts a frame; true when a new value was measured.
    fn count(&mut self) -> bool {
        self.frames += 1;
        let dt = self.since.elapsed();
        if dt < Duration::from_millis(500) {
            return false;
        }
        self.value = self.frames as f64 / dt.as_secs_f64();
        self.frames = 0;
        self.since = Instant::now();
        true
    }
}

pub(super) struct State {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    pipelines: Pipelines,
    /// The GPU mesher of `o` and `m`, made when first needed.
    mesher: Option<GpuSurface>,
    /// Showing the surface mesh (`m`) instead of the particles.
    show_surface: bool,
    /// The mesh of the simulation's current step, while it is shown: `None` until made
    /// (again after each step), `Some(None)` for an empty surface.
    surface_binding: Option<Option<SurfaceBinding>>,
    /// Surfaces meshed for the view, and the wall time they took.
    meshed: u32,
    mesh_time: Duration,
    renderer: Renderer,
    depth: wgpu::TextureView,
    /// The scene `r` resets to.
    scene: Scene,
    sim: Simulation,
    binding: ParticleBinding,
    /// The scene's mesh obstacles, drawn at their pose at the simulation's time.
    obstacles: Option<(ObstacleMeshes, ObstacleBinding)>,
    style: Style,
    camera: OrbitCamera,
    mouse: Mouse,
    paused: bool,
    substeps: u32,
    fps: Fps,
    presented: u64,
    started: Instant,
}

/// The mesher of `o` and `m`, made at its first use.
fn mesher<'a>(
    slot: &'a mut Option<GpuSurface>,
    device: &wgpu::Device,
    pipelines: &Pipelines,
) -> Result<&'a mut GpuSurface, sph_wgpu::GpuError> {
    if slot.is_none() {
        *slot = Some(GpuSurface::new(
            device,
            &SurfacePipelines::new(device, pipelines)?,
        ));
    }
    Ok(slot.as_mut().expect("made above"))
}

/// The scene's mesh obstacles on the device, bound for `renderer` (none without any).
fn scene_obstacles(
    gpu: &Gpu,
    renderer: &Renderer,
    scene: &Scene,
) -> Result<Option<(ObstacleMeshes, ObstacleBinding)>> {
    let geometry = scene.geometry()?;
    Ok(
        ObstacleMeshes::of_geometry(&gpu.device, &geometry, Opacity::Auto).map(|m| {
            let b = renderer.bind_obstacles(&gpu.device, &m);
            (m, b)
        }),
    )
}

fn new_simulation(gpu: &Gpu, pipelines: &Pipelines, scene: &Scene) -> Result<Simulation> {
    let t = Instant::now();
    let sim = Simulation::new(&gpu.device, pipelines, scene)
        .with_context(|| format!("scene {}", scene.name))?;
    console(&format!(
        "scene {}: {} particles, spacing {} m, h {} m, dt {:.3e} s, {} grid cells ({:.0} ms)",
        scene.name,
        sim.len(),
        sim.params().spacing,
        sim.params().h,
        sim.derived().dt,
        sim.num_cells(),
        t.elapsed().as_secs_f64() * 1e3
    ));
    Ok(sim)
}

fn open_window(event_loop: &ActiveEventLoop, (w, h): (u32, u32)) -> Result<Arc<Window>> {
    let attrs = Window::default_attributes()
        .with_title("sph-viewer")
        .with_inner_size(PhysicalSize::new(w, h));
    Ok(Arc::new(
        event_loop
            .create_window(attrs)
            .map_err(|e| anyhow!(no_display_help(&e)))?,
    ))
}

/// Width over height of the surface.
fn aspect(config: &wgpu::SurfaceConfiguration) -> f32 {
    config.width as f32 / config.height as f32
}

/// The default camera on a simulation's box.
fn framing(sim: &Simulation, config: &wgpu::SurfaceConfiguration) -> OrbitCamera {
    let p = sim.params();
    OrbitCamera::framing(p.box_min, p.box_max, aspect(config))
}

impl State {
    pub(super) fn new(
        event_loop: &ActiveEventLoop,
        instance: &wgpu::Instance,
        opts: &WindowOptions,
        scene: &Scene,
    ) -> Result<Self> {
        let window = open_window(event_loop, opts.size)?;
        let surface = instance
            .create_surface(window.clone())
            .context("creating the window's surface")?;
        let gpu = Gpu::for_surface(instance, &surface)?;
        let config = gpu.configure(&surface, window.inner_size())?;
        let t = Instant::now();
        let pipelines = Pipelines::new(&gpu.device)?;
        let renderer = Renderer::new(&gpu.device, config.format);
        console(&format!(
            "compute and render pipelines built ({:.0} ms)",
            t.elapsed().as_secs_f64() * 1e3
        ));
        let sim = new_simulation(&gpu, &pipelines, scene)?;
        let binding = renderer.bind_simulation(&gpu.device, &sim)?;
        let obstacles = scene_obstacles(&gpu, &renderer, scene)?;
        let mut style = Style::for_simulation(&sim);
        style.color_mode = opts.color_mode;
        let camera = framing(&sim, &config);
        let depth = depth_view(&gpu.device, config.width, config.height);
        console(CONTROLS);
        Ok(Self {
            window,
            surface,
            config,
            gpu,
            pipelines,
            mesher: None,
            show_surface: opts.surface,
            surface_binding: None,
            meshed: 0,
            mesh_time: Duration::ZERO,
            renderer,
            depth,
            scene: scene.clone(),
            sim,
            binding,
            obstacles,
            style,
            camera,
            mouse: Mouse::default(),
            paused: opts.paused,
            substeps: opts.substeps.clamp(1, MAX_SUBSTEPS),
            fps: Fps::new(),
            presented: 0,
            started: Instant::now(),
        })
    }

    /// Asks winit for the next frame.
    pub(super) fn request_redraw(&self) {
        self.window.request_redraw();
    }

    /// Frames presented since the window opened.
    pub(super) fn presented(&self) -> u64 {
        self.presented
    }

    pub(super) fn resize(&mut self, size: PhysicalSize<u32>) {
        if size.width == 0 || size.height == 0 {
            return;
        }
        self.config.width = size.width;
        self.config.height = size.height;
        self.surface.configure(&self.gpu.device, &self.config);
        self.depth = depth_view(&self.gpu.device, size.width, size.height);
    }

    fn switch_scene(&mut self, scene: &Scene, reframe: bool) -> Result<()> {
        let sim = new_simulation(&self.gpu, &self.pipelines, scene)?;
        self.binding = self.renderer.bind_simulation(&self.gpu.device, &sim)?;
        self.obstacles = scene_obstacles(&self.gpu, &self.renderer, scene)?;
        let mode = self.style.color_mode;
        self.style = Style::for_simulation(&sim);
        self.style.color_mode = mode;
        if reframe {
            self.camera = framing(&sim, &self.config);
        }
        self.sim = sim;
        self.scene = scene.clone();
        // The shown surface was the old simulation's.
        self.surface_binding = None;
        Ok(())
    }

    pub(super) fn update_title(&self) {
        self.window.set_title(&format!(
            "sph-viewer — {} — {} particles — t = {:.3} s — {:.1} fps — {} substeps/frame — {}{}",
            self.scene.name,
            self.sim.len(),
            self.sim.time(),
            self.fps.value,
            self.substeps,
            if self.show_surface {
                "surface".to_owned()
            } else {
                format!("colour: {}", self.style.color_mode.name())
            },
            if self.paused { " — PAUSED" } else { "" }
        ));
    }

    /// The line printed when the window quits after its `--frames`.
    pub(super) fn summary(&self) -> String {
        let secs = self.started.elapsed().as_secs_f64();
        format!(
            "presented {} frames in {:.2} s ({:.1} fps), t = {:.4} s simulated{}",
            self.presented,
            secs,
            self.presented as f64 / secs,
            self.sim.time(),
            if self.meshed > 0 {
                format!(
                    ", {} surfaces meshed on the GPU ({:.1} ms each)",
                    self.meshed,
                    self.mesh_time.as_secs_f64() * 1e3 / self.meshed as f64
                )
            } else {
                String::new()
            }
        )
    }

    /// The surface of the current step, meshed on the GPU and bound for drawing.
    fn mesh_on_gpu(&mut self) -> Result<Option<SurfaceBinding>> {
        let mesher = mesher(&mut self.mesher, &self.gpu.device, &self.pipelines)?;
        let mesh = mesher.reconstruct_simulation_on_gpu(
            &self.gpu.device,
            &self.gpu.queue,
            &self.sim,
            &SurfaceParams::default(),
        )?;
        Ok(mesh
            .map(|m| self.renderer.bind_surface(&self.gpu.device, &m))
            .transpose()?)
    }

    /// Meshes the current step for the surface view, counting the time it took.
    fn remesh(&mut self) {
        let t = Instant::now();
        match self.mesh_on_gpu() {
            Ok(b) => {
                self.surface_binding = Some(b);
                self.meshed += 1;
                self.mesh_time += t.elapsed();
            }
            Err(e) => {
                // Reported once; the particles are shown again and the session goes on.
                eprintln!("sph-viewer: surface failed, showing the particles: {e}");
                self.show_surface = false;
            }
        }
    }

    fn encoder(&self) -> wgpu::CommandEncoder {
        self.gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sph.viewer.frame"),
            })
    }

    /// The texture to draw the next frame into and whether the surface wants configuring
    /// anew after it; `None` when there is none to draw into this time.
    fn acquire(&mut self) -> Result<Option<(wgpu::SurfaceTexture, bool)>> {
        Ok(match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => Some((t, false)),
            // Presented all the same; the surface is configured anew once it is given back.
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some((t, true)),
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => None,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.gpu.device, &self.config);
                None
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                bail!("the surface texture failed validation")
            }
        })
    }

    /// Records the drawing of what is shown (particles, surface, or an empty surface's box)
    /// into `target`.
    fn draw(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::SurfaceTexture) {
        let view = target.texture.create_view(&Default::default());
        let uniforms = ViewUniforms::for_simulation(
            &self.camera,
            aspect(&self.config),
            &self.sim,
            &self.style,
        );
        let content = match &self.surface_binding {
            Some(Some(b)) if self.show_surface => Content::Surface(b),
            Some(None) if self.show_surface => Content::Nothing,
            _ => Content::Particles(&self.binding),
        };
        let obstacles = self.obstacles.as_ref().map(|(m, b)| {
            m.set_time(&self.gpu.queue, self.sim.time());
            b
        });
        self.renderer.draw(
            &self.gpu.queue,
            encoder,
            &view,
            &self.depth,
            content.with_obstacles(obstacles),
            &uniforms,
        );
    }

    /// Steps (unless paused), draws and presents one frame; true when one was presented.
    pub(super) fn frame(&mut self) -> Result<bool> {
        let Some((texture, suboptimal)) = self.acquire()? else {
            return Ok(false);
        };
        let mut encoder = self.encoder();
        if !self.paused {
            self.sim.step(&mut encoder, self.substeps);
            self.surface_binding = None;
        }
        if self.show_surface && self.surface_binding.is_none() {
            // The surface passes read back sizes, so the steps go first.
            let steps = std::mem::replace(&mut encoder, self.encoder());
            self.gpu.queue.submit([steps.finish()]);
            self.remesh();
        }
        self.draw(&mut encoder, &texture);
        self.gpu.queue.submit([encoder.finish()]);
        self.window.pre_present_notify();
        self.gpu.queue.present(texture);
        if suboptimal {
            self.surface.configure(&self.gpu.device, &self.config);
        }
        self.presented += 1;
        if self.fps.count() {
            self.update_title();
        }
        Ok(true)
    }

    /// A key pressed; Esc, which closes the window, is the caller's.
    pub(super) fn on_key(&mut self, key: &Key, opts: &WindowOptions) -> Result<()> {
        match key {
            Key::Named(NamedKey::Space) => {
                self.paused = !self.paused;
                console(&format!(
                    "{} at t = {:.4} s",
                    if self.paused { "paused" } else { "resumed" },
                    self.sim.time()
                ));
            }
            Key::Character(c) => self.on_character(c.as_str(), opts)?,
            _ => {}
        }
        Ok(())
    }

    fn on_character(&mut self, c: &str, opts: &WindowOptions) -> Result<()> {
        match c {
            "m" | "M" => {
                self.show_surface = !self.show_surface;
                self.surface_binding = None;
                console(if self.show_surface {
                    "surface: meshed on the GPU every frame (m for the particles)"
                } else {
                    "particles"
                });
            }
            "o" | "O" => self.export(&opts.out_dir),
            "r" | "R" => {
                let scene = self.scene.clone();
                self.switch_scene(&scene, false)?;
                console(&format!("reset {}", scene.name));
            }
            "c" | "C" => {
                self.style.color_mode = self.style.color_mode.toggled();
                console(&format!("colour by {}", self.style.color_mode.name()));
            }
            "+" | "=" => {
                self.substeps = (self.substeps * 2).min(MAX_SUBSTEPS);
                console(&format!("{} substeps per frame", self.substeps));
            }
            "-" | "_" => {
                self.substeps = (self.substeps / 2).max(1);
                console(&format!("{} substeps per frame", self.substeps));
            }
            digit => {
                let pick = digit
                    .parse::<usize>()
                    .ok()
                    .and_then(|k| k.checked_sub(1))
                    .and_then(|k| BUILTIN_NAMES.get(k));
                if let Some(name) = pick {
                    // A scene the GPU cannot run (more mesh bodies than its boundary stages
                    // take, a DFSPH scene) is said and the current one stays, rather than
                    // closing the window.
                    let switched = load_scene(name, opts.particles)
                        .and_then(|scene| self.switch_scene(&scene, true));
                    if let Err(e) = switched {
                        eprintln!("sph-viewer: cannot show {name}: {e:#}; the current scene stays");
                    }
                }
            }
        }
        Ok(())
    }

    /// `o`: the current step's surface mesh into the next free file of `dir`.
    fn export(&mut self, dir: &Path) {
        let mesher = match mesher(&mut self.mesher, &self.gpu.device, &self.pipelines) {
            Ok(m) => m,
            Err(e) => return eprintln!("sph-viewer: export failed: {e}"),
        };
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        // The export re-meshes into the buffers the shown surface was drawn from.
        self.surface_binding = None;
        if let Err(e) = export_surface(device, queue, &self.sim, mesher, dir, console) {
            // A failed export is reported and the session goes on.
            eprintln!("sph-viewer: export failed: {e}");
        }
    }

    /// Mouse buttons, motion and wheel (and shift, which turns orbiting into panning) move
    /// the camera; other events are not the mouse's.
    pub(super) fn on_pointer(&mut self, event: &WindowEvent) {
        match event {
            WindowEvent::ModifiersChanged(m) => self.mouse.shift = m.state().shift_key(),
            WindowEvent::MouseInput { state, button, .. } => {
                let down = *state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.mouse.orbiting = down,
                    MouseButton::Right | MouseButton::Middle => self.mouse.panning = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((x0, y0)) = self.mouse.position {
                    let (dx, dy) = ((position.x - x0) as f32, (position.y - y0) as f32);
                    if self.mouse.panning || (self.mouse.orbiting && self.mouse.shift) {
                        self.camera.pan(dx, dy, self.config.height as f32);
                    } else if self.mouse.orbiting {
                        self.camera.orbit(dx, dy);
                    }
                }
                self.mouse.position = Some((position.x, position.y));
            }
            WindowEvent::CursorLeft { .. } => self.mouse.position = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => *y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.zoom(steps);
            }
            _ => {}
        }
    }
}
