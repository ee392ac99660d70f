//! `sph run --png`: a rendered picture per output frame, `frame_0000.png` …, drawn by
//! sph-viewer's renderer offscreen (the viewer's camera and colours) on a headless device of
//! its own, so it works with either backend.

use anyhow::{Context, Result};
use sph_core::reference::ParticleSnapshot;
use sph_core::SimParams;
use sph_viewer::FrameWriter;
use sph_wgpu::{context, GpuContext};
use std::path::Path;

/// `frame_0007.png`.
pub fn png_name(k: u32) -> String {
    format!("frame_{k:04}.png")
}

pub struct PngFrames {
    gpu: GpuContext,
    writer: FrameWriter,
}

impl PngFrames {
    pub fn new(params: &SimParams, (width, height): (u32, u32)) -> Result<Self> {
        let gpu = context::create_headless().context("--png renders on a GPU adapter")?;
        sph_viewer::Renderer::check_adapter(&gpu.adapter)?;
        let writer = FrameWriter::new(&gpu.device, params, width, height);
        Ok(Self { gpu, writer })
    }

    /// Renders `snap` and writes it atomically to `path`.
    pub fn write(&mut self, path: &Path, snap: &ParticleSnapshot) -> Result<()> {
        let image = self
            .writer
            .render_snapshot(&self.gpu.device, &self.gpu.queue, snap)?;
        image.save_png(path)?;
        Ok(())
    }
}
