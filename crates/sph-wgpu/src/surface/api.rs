//! The mesher's entry points: positions from the CPU, a particle buffer (any stride), a
//! simulation's particles; the mesh read back or left on the GPU ([`GpuMesh`]). Each checks
//! its input as the CPU reference does, finds the grid, and hands over to
//! [`GpuSurface::mesh`], the sequence of stages.

use super::{GpuSurface, GpuSurfaceError, Input};
use crate::error::GpuError;
use crate::simulation::Simulation;
use glam::Vec3;
use sph_core::surface::{surface_grid, Mesh, SurfaceError, SurfaceParams};
use std::time::Instant;

/// A surface mesh in GPU buffers ([`GpuSurface::reconstruct_simulation_on_gpu`]), laid out
/// as [`Mesh`]: three f32 a vertex in `positions` \[m\] and in `normals` (outward, unit),
/// three u32 vertex numbers a triangle in `indices`, counter-clockwise seen from outside.
/// The buffers may be longer than the mesh; they have `STORAGE` usage.
#[derive(Clone, Copy, Debug)]
pub struct GpuMesh<'a> {
    /// Vertex positions, three f32 each \[m\].
    pub positions: &'a wgpu::Buffer,
    /// Vertex normals, three f32 each.
    pub normals: &'a wgpu::Buffer,
    /// Triangles, three u32 vertex numbers each.
    pub indices: &'a wgpu::Buffer,
    /// Vertices of the mesh.
    pub vertices: u32,
    /// Triangles of the mesh.
    pub triangles: u32,
}

impl GpuMesh<'_> {
    /// The mesh copied back into a [`Mesh`] (what the `reconstruct` methods return).
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Mesh, GpuError> {
        use crate::readback::read_buffer;
        let (v, t) = (self.vertices as usize, self.triangles as usize);
        Ok(Mesh {
            positions: read_buffer(device, queue, self.positions, 0, v, "surface positions")?,
            normals: read_buffer(device, queue, self.normals, 0, v, "surface normals")?,
            indices: read_buffer(device, queue, self.indices, 0, t, "surface indices")?,
        })
    }
}

impl GpuSurface {
    /// The surface of particles at `positions` \[m\] of lattice spacing `spacing` \[m\]: the
    /// GPU twin of [`sph_core::surface::reconstruct`] (same checks, same errors).
    pub fn reconstruct(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        positions: &[Vec3],
        spacing: f32,
        params: &SurfaceParams,
    ) -> Result<Mesh, GpuSurfaceError> {
        self.begin();
        self.bounds.reset();
        let Some(grid) = surface_grid(positions, spacing, params)? else {
            return Ok(Mesh::default());
        };
        let bounds = positions
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| {
                (lo.min(p), hi.max(p))
            });
        self.mesh(
            device,
            queue,
            Input::Positions(positions),
            bounds,
            grid,
            spacing,
            params,
            0.0,
            true,
        )
    }

    /// The surface of `count` particles whose positions (three f32) lie `stride` bytes apart
    /// from the start of `buffer` (which needs `STORAGE` usage). The bounding box is reduced
    /// on the GPU; nothing but sizes and the mesh crosses to the CPU.
    #[allow(clippy::too_many_arguments)]
    pub fn reconstruct_buffer(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        stride: u64,
        count: u32,
        spacing: f32,
        params: &SurfaceParams,
    ) -> Result<Mesh, GpuSurfaceError> {
        let particles = InBuffer {
            buffer,
            stride,
            count,
            spacing,
        };
        self.mesh_buffer(device, queue, particles, params, true)
    }

    /// As [`Self::reconstruct_buffer`], but the mesh stays in GPU buffers (for drawing, or
    /// for further passes): nothing but sizes crosses to the CPU. `None` when the surface is
    /// empty. The buffers are this surface's own, valid until its next reconstruction.
    #[allow(clippy::too_many_arguments)]
    pub fn reconstruct_buffer_on_gpu(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffer: &wgpu::Buffer,
        stride: u64,
        count: u32,
        spacing: f32,
        params: &SurfaceParams,
    ) -> Result<Option<GpuMesh<'_>>, GpuSurfaceError> {
        let particles = InBuffer {
            buffer,
            stride,
            count,
            spacing,
        };
        self.mesh_buffer(device, queue, particles, params, false)?;
        Ok(self.mesh_on_gpu())
    }

    /// The surface of a simulation's particles at its current step, at its spacing, read
    /// straight from [`Simulation::particle_buffer`].
    pub fn reconstruct_simulation(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        sim: &Simulation,
        params: &SurfaceParams,
    ) -> Result<Mesh, GpuSurfaceError> {
        self.mesh_buffer(device, queue, InBuffer::of(sim), params, true)
    }

    /// [`Self::reconstruct_buffer_on_gpu`] of a simulation's particles, at its spacing.
    pub fn reconstruct_simulation_on_gpu(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        sim: &Simulation,
        params: &SurfaceParams,
    ) -> Result<Option<GpuMesh<'_>>, GpuSurfaceError> {
        self.mesh_buffer(device, queue, InBuffer::of(sim), params, false)?;
        Ok(self.mesh_on_gpu())
    }

    /// The mesh the last reconstruction left in emission's buffers, if it has triangles.
    fn mesh_on_gpu(&self) -> Option<GpuMesh<'_>> {
        let stats = self.last.filter(|s| s.triangles > 0)?;
        let Some((positions, normals, indices)) = self.emit.last_mesh() else {
            unreachable!("a mesh with triangles was emitted into these buffers")
        };
        Some(GpuMesh {
            positions,
            normals,
            indices,
            vertices: stats.vertices,
            triangles: stats.triangles,
        })
    }

    /// Checks the buffer's layout and the parameters, reduces the box on the GPU (stage 1),
    /// makes the grid from it, and runs the other stages.
    fn mesh_buffer(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        particles: InBuffer<'_>,
        params: &SurfaceParams,
        read_back: bool,
    ) -> Result<Mesh, GpuSurfaceError> {
        let InBuffer {
            buffer,
            stride,
            count,
            spacing,
        } = particles;
        self.begin();
        if stride < 12 || !stride.is_multiple_of(4) {
            return Err(GpuSurfaceError::BadBuffer(format!(
                "stride {stride} bytes: needs a multiple of 4, at least 12"
            )));
        }
        let need = (count as u64).saturating_sub(1) * stride + 12;
        if count > 0 && buffer.size() < need {
            return Err(GpuSurfaceError::BadBuffer(format!(
                "{count} particles {stride} bytes apart need {need} bytes, the buffer has {}",
                buffer.size()
            )));
        }
        params.validate()?;
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(SurfaceError::Spacing(spacing).into());
        }
        if count == 0 {
            return Ok(Mesh::default());
        }
        let stride = (stride / 4) as u32;
        let t = Instant::now();
        let (lo, hi) = self.bounds.run(
            device,
            queue,
            &self.pipelines.bounds,
            &self.common.uniform,
            &mut self.common.staging,
            buffer,
            stride,
            count,
        )?;
        let bounds_ms = t.elapsed().as_secs_f64() * 1e3;
        // The grid depends on the positions only through their box, so this is the grid
        // the CPU reference makes from all of them.
        let grid = surface_grid(&[lo, hi], spacing, params)?.expect("two positions");
        self.mesh(
            device,
            queue,
            Input::Buffer {
                buffer,
                stride,
                count,
            },
            (lo, hi),
            grid,
            spacing,
            params,
            bounds_ms,
            read_back,
        )
    }
}

/// Particles in a GPU buffer: `count` positions (three f32) `stride` bytes apart, of lattice
/// spacing `spacing` \[m\].
#[derive(Clone, Copy)]
struct InBuffer<'a> {
    buffer: &'a wgpu::Buffer,
    stride: u64,
    count: u32,
    spacing: f32,
}

impl<'a> InBuffer<'a> {
    /// A simulation's particles, at its spacing.
    fn of(sim: &'a Simulation) -> Self {
        Self {
            buffer: sim.particle_buffer(),
            stride: std::mem::size_of::<crate::GpuParticle>() as u64,
            count: sim.len() as u32,
            spacing: sim.params().spacing,
        }
    }
}
