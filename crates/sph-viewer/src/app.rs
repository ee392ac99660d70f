//! The live window: winit 0.30's [`ApplicationHandler`], a wgpu surface presented with Fifo
//! (vsync), the simulation stepped inside the frame's own command buffer.
//!
//! Simulation and drawing are decoupled by a fixed time step: every frame advances exactly
//! `substeps` steps of the scene's Δt, whatever the frame took, so a slow frame never makes
//! the physics take larger (unstable) steps; a slow machine just shows fewer frames per
//! simulated second.

use crate::camera::OrbitCamera;
use crate::export::export_surface;
use crate::renderer::{depth_view, Content, ParticleBinding, Renderer, SurfaceBinding};
use crate::style::{ColorMode, Style};
use crate::view::ViewUniforms;
use anyhow::{anyhow, bail, Context as _, Result};
use sph_core::scene::{Scene, BUILTIN_NAMES};
use sph_core::surface::SurfaceParams;
use sph_wgpu::context::{choose_adapter, describe, ContextOptions};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{Pipelines, Simulation};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// The most substeps per frame `+` goes to.
pub const MAX_SUBSTEPS: u32 = 4096;

/// What the window shows and how it starts.
#[derive(Clone, Debug)]
pub struct WindowOptions {
    /// A built-in scene name or a scene TOML file.
    pub scene: String,
    /// Rescale the scene to about this many particles.
    pub particles: Option<usize>,
    /// Steps per frame.
    pub substeps: u32,
    /// Window size in physical pixels.
    pub size: (u32, u32),
    /// Quit after this many presented frames (for tests and timing).
    pub frames: Option<u64>,
    /// Start paused.
    pub paused: bool,
    /// Where `o` writes its meshes.
    pub out_dir: PathBuf,
    pub color_mode: ColorMode,
    /// Start showing the surface mesh instead of the particles (`m` toggles).
    pub surface: bool,
}

/// The line printed when there is no display, naming the ways to go without one.
pub fn no_display_help(cause: &dyn std::fmt::Display) -> String {
    format!(
        "cannot open a window: no display ({cause}); is DISPLAY or WAYLAND_DISPLAY set? \
         Without a display, render to a file instead: \
         `sph-viewer --scene dam_break --steps 2000 --screenshot frame.png`, \
         or run the window under Xvfb: `xvfb-run -a sph-viewer`"
    )
}

fn no_adapter_help(what: &str) -> String {
    format!(
        "{what}; install a Vulkan driver, or the software adapter lavapipe \
         (`apt-get install -y {} libvulkan1` on Debian/Ubuntu). `sph-viewer --screenshot FILE.png` \
         renders without a window (it too needs an adapter); `sph run --backend cpu` simulates \
         with none",
        sph_wgpu::error::SOFTWARE_DRIVER_PACKAGE
    )
}

/// Opens the window and runs until it is closed (or `frames` frames were presented).
pub fn run_window(opts: WindowOptions) -> Result<()> {
    let scene = load_scene(&opts.scene, opts.particles)?;
    let event_loop = EventLoop::new().map_err(|e| anyhow!(no_display_help(&e)))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    // The display handle lets the GL backend (EGL) make surfaces too; Vulkan does without.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
        Box::new(event_loop.owned_display_handle()),
    ));
    let mut app = App {
        opts,
        scene,
        instance,
        state: None,
        error: None,
    };
    event_loop.run_app(&mut app).context("event loop")?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// A scene by name or file, rescaled to `particles` when given.
pub fn load_scene(spec: &str, particles: Option<usize>) -> Result<Scene> {
    let scene = Scene::load(spec).with_context(|| {
        format!(
            "scene {spec:?} (built-in scenes: {})",
            BUILTIN_NAMES.join(", ")
        )
    })?;
    Ok(match particles {
        Some(n) => scene.with_particles(n),
        None => scene,
    })
}

struct App {
    opts: WindowOptions,
    scene: Scene,
    instance: wgpu::Instance,
    state: Option<State>,
    error: Option<anyhow::Error>,
}

struct Gpu {
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
}

#[derive(Default)]
struct Mouse {
    position: Option<(f64, f64)>,
    orbiting: bool,
    panning: bool,
    shift: bool,
}

struct Fps {
    since: Instant,
    frames: u32,
    value: f64,
}

struct State {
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
    style: Style,
    camera: OrbitCamera,
    mouse: Mouse,
    paused: bool,
    substeps: u32,
    fps: Fps,
    presented: u64,
    started: Instant,
}

/// The adapter [`choose_adapter`] prefers among those that can present to `surface`.
fn adapter_for(instance: &wgpu::Instance, surface: &wgpu::Surface<'_>) -> Result<wgpu::Adapter> {
    let opts = ContextOptions::from_env();
    let backends = opts.backends_or_all();
    let all = pollster::block_on(instance.enumerate_adapters(backends));
    if all.is_empty() {
        bail!(no_adapter_help(&format!(
            "no GPU adapter found (backends {backends:?})"
        )));
    }
    let seen: Vec<String> = all.iter().map(|a| describe(&a.get_info())).collect();
    let presenting = all.into_iter().filter(|a| a.is_surface_supported(surface));
    choose_adapter(presenting, &opts).ok_or_else(|| {
        anyhow!(no_adapter_help(&format!(
            "no adapter can present to this window{}; adapters seen: {}",
            opts.adapter_name
                .as_ref()
                .map(|n| format!(" with a name containing {n:?} (WGPU_ADAPTER_NAME)"))
                .unwrap_or_default(),
            seen.join("; ")
        )))
    })
}

fn console(line: &str) {
    println!("sph-viewer: {line}");
}

/// The mesher of `o` and `m`, made at its first use.
fn mesher<'a>(
    slot: &'a mut Option<GpuSurface>,
    device: &wgpu::Device,
    pipelines: &Pipelines,
) -> &'a mut GpuSurface {
    slot.get_or_insert_with(|| GpuSurface::new(device, &SurfacePipelines::new(device, pipelines)))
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

impl State {
    fn new(
        event_loop: &ActiveEventLoop,
        instance: &wgpu::Instance,
        opts: &WindowOptions,
        scene: &Scene,
    ) -> Result<Self> {
        let (w, h) = opts.size;
        let attrs = Window::default_attributes()
            .with_title("sph-viewer")
            .with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| anyhow!(no_display_help(&e)))?,
        );
        let surface = instance
            .create_surface(window.clone())
            .context("creating the window's surface")?;
        let adapter = adapter_for(instance, &surface)?;
        console(&format!("adapter {}", describe(&adapter.get_info())));
        Renderer::check_adapter(&adapter)?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sph.viewer.device"),
            required_features: wgpu::Features::empty(),
            // The adapter's own limits, so large scenes fit as they do headless.
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .context("requesting a device")?;
        let gpu = Gpu {
            adapter,
            device,
            queue,
        };
        let size = window.inner_size();
        let caps = surface.get_capabilities(&gpu.adapter);
        // An sRGB target: the shaders write linear colour.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the surface offers no format"))?;
        let mut config = surface
            .get_default_config(&gpu.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| anyhow!("the adapter cannot present to this surface"))?;
        config.format = format;
        config.present_mode = wgpu::PresentMode::Fifo;
        surface.configure(&gpu.device, &config);
        console(&format!(
            "window {}x{}, surface {:?}, present mode {:?}",
            config.width, config.height, config.format, config.present_mode
        ));
        let t = Instant::now();
        let pipelines = Pipelines::new(&gpu.device);
        let renderer = Renderer::new(&gpu.device, format);
        console(&format!(
            "compute and render pipelines built ({:.0} ms)",
            t.elapsed().as_secs_f64() * 1e3
        ));
        let sim = new_simulation(&gpu, &pipelines, scene)?;
        let binding = renderer.bind_simulation(&gpu.device, &sim)?;
        let mut style = Style::for_simulation(&sim);
        style.color_mode = opts.color_mode;
        let aspect = config.width as f32 / config.height as f32;
        let p = sim.params();
        let camera = OrbitCamera::framing(p.box_min, p.box_max, aspect);
        let depth = depth_view(&gpu.device, config.width, config.height);
        console(
            "controls: space pause/resume, m surface/particles, o export surface, r reset, 1-4 scenes, +/- substeps, \
             c colour by speed/density, left drag orbit, right drag (or shift) pan, wheel zoom, Esc quit",
        );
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
            style,
            camera,
            mouse: Mouse::default(),
            paused: opts.paused,
            substeps: opts.substeps.clamp(1, MAX_SUBSTEPS),
            fps: Fps {
                since: Instant::now(),
                frames: 0,
                value: 0.0,
            },
            presented: 0,
            started: Instant::now(),
        })
    }

    fn resize(&mut self, size: PhysicalSize<u32>) {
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
        let mode = self.style.color_mode;
        self.style = Style::for_simulation(&sim);
        self.style.color_mode = mode;
        if reframe {
            let p = sim.params();
            let aspect = self.config.width as f32 / self.config.height as f32;
            self.camera = OrbitCamera::framing(p.box_min, p.box_max, aspect);
        }
        self.sim = sim;
        self.scene = scene.clone();
        // The shown surface was the old simulation's.
        self.surface_binding = None;
        Ok(())
    }

    fn update_title(&self) {
        self.window.set_title(&format!(
            "sph-viewer — {} — {} particles — t = {:.3} s — {:.1} fps — {} substeps/frame — {}{}",
            self.sim_name(),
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

    /// The surface of the current step, meshed on the GPU and bound for drawing.
    fn mesh_on_gpu(&mut self) -> Result<Option<SurfaceBinding>> {
        let mesher = mesher(&mut self.mesher, &self.gpu.device, &self.pipelines);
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

    fn sim_name(&self) -> &str {
        &self.scene.name
    }

    /// Steps (unless paused), draws and presents one frame; true when one was presented.
    fn frame(&mut self) -> Result<bool> {
        let (texture, suboptimal) = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => (t, false),
            // Presented all the same; the surface is configured anew once it is given back.
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => (t, true),
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(false)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.gpu.device, &self.config);
                return Ok(false);
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                bail!("the surface texture failed validation")
            }
        };
        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sph.viewer.frame"),
            });
        if !self.paused {
            self.sim.step(&mut encoder, self.substeps);
            self.surface_binding = None;
        }
        if self.show_surface && self.surface_binding.is_none() {
            // The surface passes read back sizes, so the steps go first.
            self.gpu.queue.submit([std::mem::replace(
                &mut encoder,
                self.gpu
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("sph.viewer.frame"),
                    }),
            )
            .finish()]);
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
        let view = texture.texture.create_view(&Default::default());
        let aspect = self.config.width as f32 / self.config.height as f32;
        let uniforms = ViewUniforms::for_simulation(&self.camera, aspect, &self.sim, &self.style);
        let content = match &self.surface_binding {
            Some(Some(b)) if self.show_surface => Content::Surface(b),
            Some(None) if self.show_surface => Content::Nothing,
            _ => Content::Particles(&self.binding),
        };
        self.renderer.draw(
            &self.gpu.queue,
            &mut encoder,
            &view,
            &self.depth,
            content,
            &uniforms,
        );
        self.gpu.queue.submit([encoder.finish()]);
        self.window.pre_present_notify();
        self.gpu.queue.present(texture);
        if suboptimal {
            self.surface.configure(&self.gpu.device, &self.config);
        }
        self.presented += 1;
        self.fps.frames += 1;
        let dt = self.fps.since.elapsed();
        if dt >= Duration::from_millis(500) {
            self.fps.value = self.fps.frames as f64 / dt.as_secs_f64();
            self.fps.frames = 0;
            self.fps.since = Instant::now();
            self.update_title();
        }
        Ok(true)
    }
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key) -> Result<()> {
        let Some(st) = self.state.as_mut() else {
            return Ok(());
        };
        match key {
            Key::Named(NamedKey::Escape) => event_loop.exit(),
            Key::Named(NamedKey::Space) => {
                st.paused = !st.paused;
                console(&format!(
                    "{} at t = {:.4} s",
                    if st.paused { "paused" } else { "resumed" },
                    st.sim.time()
                ));
            }
            Key::Character(c) => match c.as_str() {
                "m" | "M" => {
                    st.show_surface = !st.show_surface;
                    st.surface_binding = None;
                    console(if st.show_surface {
                        "surface: meshed on the GPU every frame (m for the particles)"
                    } else {
                        "particles"
                    });
                }
                "o" | "O" => {
                    let dir = self.opts.out_dir.clone();
                    let mesher = mesher(&mut st.mesher, &st.gpu.device, &st.pipelines);
                    let (device, queue) = (&st.gpu.device, &st.gpu.queue);
                    // The export re-meshes into the buffers the shown surface was drawn from.
                    st.surface_binding = None;
                    if let Err(e) = export_surface(device, queue, &st.sim, mesher, &dir, console) {
                        // A failed export is reported and the session goes on.
                        eprintln!("sph-viewer: export failed: {e}");
                    }
                }
                "r" | "R" => {
                    let scene = st.scene.clone();
                    st.switch_scene(&scene, false)?;
                    console(&format!("reset {}", scene.name));
                }
                "c" | "C" => {
                    st.style.color_mode = st.style.color_mode.toggled();
                    console(&format!("colour by {}", st.style.color_mode.name()));
                }
                "+" | "=" => {
                    st.substeps = (st.substeps * 2).min(MAX_SUBSTEPS);
                    console(&format!("{} substeps per frame", st.substeps));
                }
                "-" | "_" => {
                    st.substeps = (st.substeps / 2).max(1);
                    console(&format!("{} substeps per frame", st.substeps));
                }
                digit => {
                    let pick = digit
                        .parse::<usize>()
                        .ok()
                        .and_then(|k| k.checked_sub(1))
                        .and_then(|k| BUILTIN_NAMES.get(k));
                    if let Some(name) = pick {
                        let scene = load_scene(name, self.opts.particles)?;
                        st.switch_scene(&scene, true)?;
                    }
                }
            },
            _ => {}
        }
        st.update_title();
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match State::new(event_loop, &self.instance, &self.opts, &self.scene) {
            Ok(st) => {
                st.update_title();
                st.window.request_redraw();
                self.state = Some(st);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(st) = self.state.as_mut() else {
            return;
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => st.resize(size),
            WindowEvent::RedrawRequested => match st.frame() {
                Ok(_) => {
                    if self.opts.frames.is_some_and(|n| st.presented >= n) {
                        let secs = st.started.elapsed().as_secs_f64();
                        console(&format!(
                            "presented {} frames in {:.2} s ({:.1} fps), t = {:.4} s simulated{}",
                            st.presented,
                            secs,
                            st.presented as f64 / secs,
                            st.sim.time(),
                            if st.meshed > 0 {
                                format!(
                                    ", {} surfaces meshed on the GPU ({:.1} ms each)",
                                    st.meshed,
                                    st.mesh_time.as_secs_f64() * 1e3 / st.meshed as f64
                                )
                            } else {
                                String::new()
                            }
                        ));
                        event_loop.exit();
                    }
                }
                Err(e) => self.fail(event_loop, e),
            },
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && !event.repeat =>
            {
                if let Err(e) = self.key(event_loop, &event.logical_key) {
                    self.fail(event_loop, e);
                }
            }
            WindowEvent::ModifiersChanged(m) => st.mouse.shift = m.state().shift_key(),
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => st.mouse.orbiting = down,
                    MouseButton::Right | MouseButton::Middle => st.mouse.panning = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((x0, y0)) = st.mouse.position {
                    let (dx, dy) = ((position.x - x0) as f32, (position.y - y0) as f32);
                    if st.mouse.panning || (st.mouse.orbiting && st.mouse.shift) {
                        st.camera.pan(dx, dy, st.config.height as f32);
                    } else if st.mouse.orbiting {
                        st.camera.orbit(dx, dy);
                    }
                }
                st.mouse.position = Some((position.x, position.y));
            }
            WindowEvent::CursorLeft { .. } => st.mouse.position = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                st.camera.zoom(steps);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // Fifo paces the loop: each redraw waits for the next vertical blank.
        if let Some(st) = &self.state {
            st.window.request_redraw();
        }
    }
}
