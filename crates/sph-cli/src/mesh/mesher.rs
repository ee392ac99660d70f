//! Where `sph mesh` makes its meshes: the CPU reference or the GPU, chosen once, the GPU's
//! pipelines and buffers kept from frame to frame of a sequence.

use crate::backend::BackendKind;
use anyhow::Result;
use glam::Vec3;
use sph_core::surface::{reconstruct, Mesh, SurfaceParams};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{GpuContext, Pipelines};

/// Meshes on the GPU, pipelines compiled once.
pub struct GpuMesher {
    ctx: GpuContext,
    surface: GpuSurface,
}

impl GpuMesher {
    pub fn new(ctx: GpuContext) -> Result<Self> {
        let pipelines = Pipelines::new(&ctx.device)?;
        let surface = GpuSurface::new(
            &ctx.device,
            &SurfacePipelines::new(&ctx.device, &pipelines)?,
        );
        Ok(Self { ctx, surface })
    }

    pub fn adapter(&self) -> String {
        sph_wgpu::context::describe(&self.ctx.info)
    }

    pub fn mesh(&mut self, pos: &[Vec3], spacing: f32, params: &SurfaceParams) -> Result<Mesh> {
        Ok(self
            .surface
            .reconstruct(&self.ctx.device, &self.ctx.queue, pos, spacing, params)?)
    }
}

/// Where meshes are made: chosen once, the GPU's pipelines and buffers kept across frames.
pub enum Mesher {
    Cpu,
    Gpu(Box<GpuMesher>),
}

impl Mesher {
    pub fn new(backend: BackendKind) -> Result<Self> {
        Ok(match backend {
            BackendKind::Cpu => Self::Cpu,
            BackendKind::Gpu => Self::Gpu(Box::new(GpuMesher::new(sph_wgpu::create_headless()?)?)),
            BackendKind::Auto => match crate::backend::auto_context("meshing") {
                Some(ctx) => Self::Gpu(Box::new(GpuMesher::new(ctx)?)),
                None => Self::Cpu,
            },
        })
    }

    pub fn adapter(&self) -> String {
        match self {
            Self::Cpu => sph_core::reference::describe_cpu(),
            Self::Gpu(g) => g.adapter(),
        }
    }

    pub fn mesh(&mut self, pos: &[Vec3], spacing: f32, params: &SurfaceParams) -> Result<Mesh> {
        match self {
            Self::Cpu => Ok(reconstruct(pos, spacing, params)?),
            Self::Gpu(g) => g.mesh(pos, spacing, params),
        }
    }
}
