//! `sph run --png`: a rendered picture per output frame, `frame_0000.png` …, drawn by
//! sph-viewer's renderer offscreen (the viewer's camera and colours) on a headless device of
//! its own, so it works with either backend: the particles, or (`--png-view surface`) the
//! fluid's surface, meshed there on the GPU; the scene's mesh obstacles with either, at
//! their pose at the frame's time (obstacles opaque, containers see-through).

use anyhow::{Context, Result};
use clap::ValueEnum;
use sph_core::reference::ParticleSnapshot;
use sph_core::scene::SceneGeometry;
use sph_core::surface::SurfaceParams;
use sph_core::SimParams;
use sph_viewer::{FrameWriter, ObstacleMeshes, Opacity};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{context, GpuContext, Pipelines};
use std::path::Path;

/// `frame_0007.png`.
pub fn png_name(k: u32) -> String {
    format!("frame_{k:04}.png")
}

/// `--png-view` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PngView {
    /// The particles as shaded spheres, coloured by speed.
    Particles,
    /// The fluid's surface mesh (the --cell, --radius, --iso settings, the isotropic kernel,
    /// as the viewer draws it), shaded as water.
    Surface,
}

pub struct PngFrames {
    gpu: GpuContext,
    writer: FrameWriter,
    /// The mesher, its settings and the particles' spacing, for the surface view.
    surface: Option<(GpuSurface, SurfaceParams, f32)>,
}

impl PngFrames {
    /// Pictures of a scene with `params`, drawing `geometry`'s obstacles with the fluid
    /// (obstacles opaque, containers see-through).
    pub fn new(
        params: &SimParams,
        geometry: &SceneGeometry,
        (width, height): (u32, u32),
        view: PngView,
        surface: &SurfaceParams,
    ) -> Result<Self> {
        let gpu = context::create_headless().context("--png renders on a GPU adapter")?;
        sph_viewer::Renderer::check_adapter(&gpu.adapter)?;
        let mut writer = FrameWriter::new(&gpu.device, params, width, height);
        let obstacles = ObstacleMeshes::of_geometry(&gpu.device, geometry, Opacity::Auto);
        writer.set_obstacles(&gpu.device, obstacles);
        let surface = (view == PngView::Surface)
            .then(|| -> Result<_> {
                let pipelines = Pipelines::new(&gpu.device)?;
                let mesher = GpuSurface::new(
                    &gpu.device,
                    &SurfacePipelines::new(&gpu.device, &pipelines)?,
                );
                // Drawn with the isotropic kernel, the cheaper one, as the viewer's surface
                // view is (the mesh files of --mesh keep the kernel asked for).
                let iso = SurfaceParams {
                    kernel: sph_core::surface::SurfaceKernel::Isotropic,
                    ..*surface
                };
                Ok((mesher, iso, params.spacing))
            })
            .transpose()?;
        Ok(Self {
            gpu,
            writer,
            surface,
        })
    }

    /// Renders `snap`, the particles at time `t` \[s\] (where the moving obstacles are drawn),
    /// and writes it atomically to `path`.
    pub fn write(&mut self, path: &Path, snap: &ParticleSnapshot, t: f64) -> Result<()> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        self.writer.set_time(queue, t);
        let image = match &mut self.surface {
            None => self.writer.render_snapshot(device, queue, snap)?,
            Some((mesher, params, spacing)) => self
                .writer
                .render_snapshot_surface(device, queue, snap, mesher, *spacing, params)?,
        };
        image.save_png(path)?;
        Ok(())
    }
}
