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
    /// The mesher on `ctx`, or the device's reason it cannot mesh (a limit too low).
    pub fn new(ctx: GpuContext) -> Result<Self, sph_wgpu::GpuError> {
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
    /// The mesher of `backend` (both have both kernels).
    pub fn new(backend: BackendKind) -> Result<Self> {
        Ok(match backend {
            BackendKind::Cpu => Self::Cpu,
            BackendKind::Gpu => Self::Gpu(Box::new(GpuMesher::new(sph_wgpu::create_headless()?)?)),
            BackendKind::Auto => Self::auto(crate::backend::auto_context("meshing")),
        })
    }

    /// `--backend auto` given the GPU it found, if any: the GPU mesher where the device can
    /// run it, else the CPU with a one-line note (a device below the mesher's limits, as one
    /// with the downlevel 4 storage buffers a stage, meshes on the CPU instead of failing).
    pub fn auto(ctx: Option<GpuContext>) -> Self {
        let Some(ctx) = ctx else {
            return Self::Cpu;
        };
        let name = ctx.info.name.clone();
        match GpuMesher::new(ctx) {
            Ok(g) => Self::Gpu(Box::new(g)),
            Err(e) => {
                crate::warn!("note: {name} cannot run the GPU mesher ({e}); meshing on the CPU");
                Self::Cpu
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The adapter's device again, with `limits`.
    fn context_with(limits: wgpu::Limits) -> GpuContext {
        let base = sph_wgpu::create_headless().expect("an adapter (lavapipe)");
        let (device, queue) =
            pollster::block_on(base.adapter.request_device(&wgpu::DeviceDescriptor {
                label: Some("sph.test.limited"),
                required_limits: limits,
                ..Default::default()
            }))
            .expect("a device with these limits");
        GpuContext {
            device,
            queue,
            ..base
        }
    }

    #[test]
    fn auto_meshes_on_the_cpu_where_the_device_is_below_the_mesher() {
        let downlevel = context_with(wgpu::Limits::downlevel_defaults());
        assert!(
            downlevel
                .device
                .limits()
                .max_storage_buffers_per_shader_stage
                < 8
        );
        assert!(matches!(Mesher::auto(Some(downlevel)), Mesher::Cpu));
        // The same adapter at the mesher's limits keeps the GPU, and it meshes.
        let full = context_with(sph_wgpu::required_limits());
        let mut m = Mesher::auto(Some(full));
        assert!(matches!(m, Mesher::Gpu(_)));
        let pos: Vec<Vec3> = (0..300)
            .map(|i| Vec3::new((i % 7) as f32, (i / 7 % 6) as f32, (i / 42) as f32) * 0.01)
            .collect();
        let params = SurfaceParams::default();
        let (gpu, cpu) = (
            m.mesh(&pos, 0.01, &params).unwrap(),
            reconstruct(&pos, 0.01, &params).unwrap(),
        );
        assert!(gpu.is_closed_manifold());
        assert_eq!(gpu.triangle_count(), cpu.triangle_count());
        assert!((gpu.volume() / cpu.volume() - 1.0).abs() < 1e-4);
        assert!(matches!(Mesher::auto(None), Mesher::Cpu));
    }

    #[test]
    fn the_gpu_mesher_has_the_default_anisotropic_kernel() {
        let mut m = Mesher::new(BackendKind::Gpu).unwrap();
        assert!(matches!(m, Mesher::Gpu(_)));
        // A slab with a droplet beside it: the kernel the isotropic one would lose.
        let mut pos: Vec<Vec3> = (0..400)
            .map(|i| Vec3::new((i % 10) as f32, (i / 10 % 10) as f32, (i / 100) as f32) * 0.01)
            .collect();
        pos.push(Vec3::new(0.2, 0.03, 0.02));
        let params = SurfaceParams {
            kernel: sph_core::surface::SurfaceKernel::Anisotropic,
            ..SurfaceParams::default()
        };
        let (gpu, cpu) = (
            m.mesh(&pos, 0.01, &params).unwrap(),
            reconstruct(&pos, 0.01, &params).unwrap(),
        );
        assert!(gpu.is_closed_manifold());
        assert_eq!(gpu.euler_characteristic(), 4, "slab and droplet");
        let (g, c) = (gpu.triangle_count() as f64, cpu.triangle_count() as f64);
        assert!((g / c - 1.0).abs() < 0.01, "{g} vs {c} triangles");
        assert!((gpu.volume() / cpu.volume() - 1.0).abs() < 0.005);
    }
}
