//! The GPU backend of DFSPH: sph-wgpu's [`DfsphSimulation`] behind the [`Solver`] trait. A
//! step submits its own work and reads its solves' control block back (see
//! `sph_wgpu::dfsph`), so pass times are wall-clock per part of the step.

use crate::backend::{Advanced, BackendKind, Clock, Solver, SolverInfo};
use crate::solve_stats::SolveStats;
use anyhow::Result;
use sph_core::diagnostics::Diagnostics;
use sph_core::reference::ParticleSnapshot;
use sph_core::scene::Scene;
use sph_core::surface::{Mesh, SurfaceParams};
use sph_wgpu::surface::GpuSurface;
use sph_wgpu::{context, DfsphPipelines, DfsphSimulation, GpuContext, Pipelines};
use std::time::Duration;

pub struct GpuDfsph {
    ctx: GpuContext,
    sim: DfsphSimulation,
    pipelines: Pipelines,
    surface: Option<GpuSurface>,
    info: SolverInfo,
    totals: SolveStats,
}

impl GpuDfsph {
    pub fn new(ctx: GpuContext, scene: &Scene) -> Result<Self> {
        let pipelines = Pipelines::new(&ctx.device)?;
        let dfsph = DfsphPipelines::new(&ctx.device)?;
        let mut sim = DfsphSimulation::new(&ctx.device, &pipelines, &dfsph, scene)?;
        sim.evaluate(&ctx.device, &ctx.queue)?;
        let info = SolverInfo {
            backend: BackendKind::Gpu.name(),
            adapter: context::describe(&ctx.info),
            particles: sim.len(),
            params: *sim.params(),
            derived: *sim.derived(),
            grid: *sim.grid(),
        };
        Ok(Self {
            ctx,
            sim,
            pipelines,
            surface: None,
            info,
            totals: SolveStats::default(),
        })
    }
}

impl Solver for GpuDfsph {
    fn info(&self) -> &SolverInfo {
        &self.info
    }
    fn clock(&self) -> Clock {
        Clock::Adaptive {
            dt_min: self.info.params.dfsph.dt_min,
            dt_max: self.sim.dt_cap(),
        }
    }
    fn advance(&mut self, n: u64, until: f64) -> Result<Advanced> {
        let mut done = Advanced::default();
        let (device, queue) = (&self.ctx.device, &self.ctx.queue);
        while done.steps < n && self.sim.time() < until {
            let step = if until.is_finite() {
                self.sim.step_toward(device, queue, until)?
            } else {
                self.sim.step(device, queue)?
            };
            self.totals.add(&step, &self.info.params.dfsph);
            done.dfsph.push(step);
            done.steps += 1;
        }
        Ok(done)
    }
    fn steps(&self) -> u64 {
        self.sim.totals().steps
    }
    fn gpu_bytes(&self) -> Option<u64> {
        Some(self.sim.gpu_bytes())
    }
    fn time(&self) -> f64 {
        self.sim.time()
    }
    fn solve_totals(&self) -> Option<SolveStats> {
        Some(self.totals)
    }
    fn snapshot(&mut self) -> Result<ParticleSnapshot> {
        Ok(self
            .sim
            .simulation()
            .read_particles(&self.ctx.device, &self.ctx.queue)?)
    }
    fn diagnostics(&mut self) -> Result<Diagnostics> {
        Ok(self
            .sim
            .simulation()
            .diagnostics(&self.ctx.device, &self.ctx.queue)?)
    }
    fn mean_neighbours(&mut self) -> Result<f64> {
        let s = self.snapshot()?;
        Ok(s.mean_neighbours())
    }
    fn pass_times(&self) -> Vec<(String, Duration)> {
        let t = self.sim.times();
        [
            ("divergence", t.divergence),
            ("density_solve", t.density),
            ("evaluate", t.evaluate),
        ]
        .into_iter()
        .map(|(n, d)| (n.to_owned(), d))
        .collect()
    }
    fn surface(&mut self, _snap: &ParticleSnapshot, params: &SurfaceParams) -> Result<Mesh> {
        let gpu = (&self.ctx, &self.pipelines, self.sim.simulation());
        crate::gpu::mesh_on_gpu(&mut self.surface, gpu, params)
    }
}
