//! The GPU backend: sph-wgpu's [`Simulation`] behind the [`Solver`] trait. Pass times come
//! from timestamp queries where the adapter has them.

use crate::backend::{fixed_steps, Advanced, BackendKind, Solver, SolverInfo};
use anyhow::Result;
use sph_core::diagnostics::Diagnostics;
use sph_core::reference::{BodyForce, ParticleSnapshot};
use sph_core::scene::Scene;
use sph_core::surface::{Mesh, SurfaceParams};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{context, GpuContext, Pipelines, Simulation};
use std::time::Duration;

/// Substeps per submission: what one query set can time (4096 queries, 16 per step).
const CHUNK: u64 = 256;

pub struct Gpu {
    ctx: GpuContext,
    sim: Simulation,
    pipelines: Pipelines,
    /// Made at the first mesh (its shaders compile only when meshes are asked for).
    surface: Option<GpuSurface>,
    info: SolverInfo,
    timed: bool,
    times: Vec<(String, Duration)>,
}

impl Gpu {
    pub fn new(ctx: GpuContext, scene: &Scene) -> Result<Self> {
        let pipelines = Pipelines::new(&ctx.device)?;
        let mut sim = Simulation::new(&ctx.device, &pipelines, scene)?;
        let timed = sim.enable_timestamps(&ctx.device, &ctx.queue, CHUNK as u32);
        let info = SolverInfo {
            backend: BackendKind::Gpu.name(),
            adapter: context::describe(&ctx.info),
            particles: sim.len(),
            params: *sim.params(),
            derived: *sim.derived(),
            grid: *sim.grid(),
        };
        let times = sim
            .stage_names()
            .into_iter()
            .map(|s| (s.to_owned(), Duration::ZERO))
            .collect();
        Ok(Self {
            info,
            ctx,
            sim,
            pipelines,
            surface: None,
            timed,
            times,
        })
    }
}

impl Gpu {
    /// Advances `n` steps, [`CHUNK`] to a submission.
    fn step(&mut self, n: u64) -> Result<()> {
        let mut left = n;
        while left > 0 {
            let k = left.min(CHUNK);
            let mut enc = self.ctx.device.create_command_encoder(&Default::default());
            self.sim.step(&mut enc, k as u32);
            self.ctx.queue.submit([enc.finish()]);
            // Reading the timestamps waits for the GPU; without them, wait here, so that a
            // caller timing `step` times the work.
            match self.sim.read_pass_times(&self.ctx.device)? {
                Some(t) if self.timed => {
                    for (name, ms) in &t.per_step_ms {
                        if let Some((_, total)) = self.times.iter_mut().find(|(n, _)| n == name) {
                            *total += Duration::from_secs_f64(ms * 1e-3 * t.steps as f64);
                        }
                    }
                }
                _ => {
                    self.ctx.device.poll(wgpu::PollType::wait_indefinitely())?;
                }
            }
            left -= k;
        }
        Ok(())
    }
}

impl Solver for Gpu {
    fn info(&self) -> &SolverInfo {
        &self.info
    }
    fn advance(&mut self, n: u64, until: f64) -> Result<Advanced> {
        let steps = fixed_steps(self.sim.steps(), self.info.derived.dt, n, until);
        self.step(steps)?;
        Ok(Advanced {
            steps,
            dfsph: Vec::new(),
        })
    }
    fn steps(&self) -> u64 {
        self.sim.steps()
    }
    fn obstacle_forces(&self) -> Vec<BodyForce> {
        // Read back only here (once a frame): 80 bytes a boundary particle.
        self.sim
            .obstacle_forces(&self.ctx.device, &self.ctx.queue)
            .unwrap_or_else(|e| {
                crate::warn!("warning: {e}; the obstacles' forces are left out of this frame");
                Vec::new()
            })
    }
    fn boundary_counts(&self) -> Vec<usize> {
        self.sim.boundary_counts()
    }
    fn kept_out(&self) -> u64 {
        self.sim
            .kept_out(&self.ctx.device, &self.ctx.queue)
            .unwrap_or_else(|e| {
                crate::warn!("warning: {e}; the keep-out count is left out");
                0
            })
    }
    fn gpu_bytes(&self) -> Option<u64> {
        Some(self.sim.gpu_bytes())
    }
    fn snapshot(&mut self) -> Result<ParticleSnapshot> {
        Ok(self.sim.read_particles(&self.ctx.device, &self.ctx.queue)?)
    }
    fn diagnostics(&mut self) -> Result<Diagnostics> {
        Ok(self.sim.diagnostics(&self.ctx.device, &self.ctx.queue)?)
    }
    fn mean_neighbours(&mut self) -> Result<f64> {
        let s = self.snapshot()?;
        Ok(s.mean_neighbours())
    }
    fn pass_times(&self) -> Vec<(String, Duration)> {
        self.times.clone()
    }
    fn stop_pass_timing(&mut self) {
        self.sim.disable_timestamps();
        self.timed = false;
    }
    fn pass_timing_costs(&self) -> bool {
        self.timed
    }
    fn surface(&mut self, _snap: &ParticleSnapshot, params: &SurfaceParams) -> Result<Mesh> {
        let gpu = (&self.ctx, &self.pipelines, &self.sim);
        mesh_on_gpu(&mut self.surface, gpu, params)
    }
}

/// The surface of a GPU simulation's particles, by the GPU mesher (made at the first call
/// into `slot`) straight from the particle buffer, with either kernel. Both GPU solvers mesh
/// through it.
pub fn mesh_on_gpu(
    slot: &mut Option<GpuSurface>,
    (ctx, pipelines, sim): (&GpuContext, &Pipelines, &Simulation),
    params: &SurfaceParams,
) -> Result<Mesh> {
    let device = &ctx.device;
    let surface = match slot {
        Some(s) => s,
        None => slot.insert(GpuSurface::new(
            device,
            &SurfacePipelines::new(device, pipelines)?,
        )),
    };
    Ok(surface.reconstruct_simulation(device, &ctx.queue, sim, params)?)
}
