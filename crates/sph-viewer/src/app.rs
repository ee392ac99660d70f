//! The live window: winit 0.30's [`ApplicationHandler`], a wgpu surface presented with Fifo
//! (vsync), the simulation stepped inside the frame's own command buffer. This module is the
//! winit side (options, the event loop, events handed on); `state` holds what the open window
//! draws and how keys and mouse change it, `gpu` its adapter, device and surface.
//!
//! Simulation and drawing are decoupled by a fixed time step: every frame advances exactly
//! `substeps` steps of the scene's Δt, whatever the frame took, so a slow frame never makes
//! the physics take larger (unstable) steps; a slow machine just shows fewer frames per
//! simulated second.

mod gpu;
mod state;

use crate::style::ColorMode;
use anyhow::{anyhow, Context as _, Result};
use sph_core::scene::{Scene, BUILTIN_NAMES};
use state::State;
use std::path::PathBuf;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::WindowId;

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

fn console(line: &str) {
    println!("sph-viewer: {line}");
}

struct App {
    opts: WindowOptions,
    scene: Scene,
    instance: wgpu::Instance,
    /// The open window, once winit has resumed the application.
    state: Option<State>,
    /// The first error, returned by [`run_window`] once the loop has ended.
    error: Option<anyhow::Error>,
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
            _ => st.on_key(key, &self.opts)?,
        }
        st.update_title();
        Ok(())
    }

    /// Draws a frame, and quits once the frames asked for are presented.
    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let Some(st) = self.state.as_mut() else {
            return;
        };
        match st.frame() {
            Ok(_) => {
                if self.opts.frames.is_some_and(|n| st.presented() >= n) {
                    console(&st.summary());
                    event_loop.exit();
                }
            }
            Err(e) => self.fail(event_loop, e),
        }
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
                st.request_redraw();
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
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && !event.repeat =>
            {
                if let Err(e) = self.key(event_loop, &event.logical_key) {
                    self.fail(event_loop, e);
                }
            }
            other => st.on_pointer(&other),
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // Fifo paces the loop: each redraw waits for the next vertical blank.
        if let Some(st) = &self.state {
            st.request_redraw();
        }
    }
}
