//! `sph.Simulation`: a scene running on the CPU reference solver or on sph-wgpu's compute
//! passes, stepped from Python with the GIL released (and Ctrl-C honoured between chunks of
//! steps), read back as [`Particles`], measured, meshed and written out.

use crate::device::{self, BackendKind};
use crate::errors::{gpu_error, surface_error, value_error};
use crate::mesh::{surface_params, PyMesh};
use crate::particles::{Columns, Notes, Order, Particles};
use crate::scene::PyScene;
use glam::Vec3;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sph_core::diagnostics::Diagnostics;
use sph_core::params::MAX_TOTAL_STEPS;
use sph_core::reference::{CpuSolver, DfsphSolver};
use sph_core::scene::Scene;
use sph_core::surface::{reconstruct, Mesh};
use sph_core::{Derived, SimParams, Solver as SolverKind};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines};
use sph_wgpu::{
    DfsphPipelines, DfsphSimulation, GpuContext, ParticleBuffer, Pipelines, Simulation,
};
use std::path::PathBuf;

/// GPU substeps recorded into one command buffer (as `sph run` records them), and the most
/// steps between two checks for Ctrl-C.
const CHUNK: u64 = 256;

/// Particle·steps between two checks for Ctrl-C on the CPU (about a tenth of a second here).
const CPU_CHUNK_WORK: u64 = 100_000;

/// The GPU side: the device, the compiled passes, the scene's state, and the mesher (made at
/// the first mesh).
struct Gpu {
    ctx: GpuContext,
    pipelines: Pipelines,
    sim: Simulation,
    surface: Option<GpuSurface>,
}

impl Gpu {
    fn step(&mut self, n: u64) -> PyResult<()> {
        let mut left = n;
        while left > 0 {
            let k = left.min(CHUNK);
            let mut enc = self.ctx.device.create_command_encoder(&Default::default());
            self.sim.step(&mut enc, k as u32);
            self.ctx.queue.submit([enc.finish()]);
            left -= k;
        }
        self.ctx
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| PyRuntimeError::new_err(format!("waiting for the GPU failed: {e}")))?;
        Ok(())
    }
}

/// DFSPH on the GPU: the device, the compiled passes, the scene's state, the mesher.
struct GpuDfsph {
    ctx: GpuContext,
    pipelines: Pipelines,
    sim: DfsphSimulation,
    surface: Option<GpuSurface>,
}

enum Solver {
    Cpu(Box<CpuSolver>),
    /// `solver = "dfsph"` on the CPU.
    Dfsph(Box<DfsphSolver>),
    Gpu(Box<Gpu>),
    /// `solver = "dfsph"` on the GPU.
    GpuDfsph(Box<GpuDfsph>),
}

/// A DFSPH step that could not be taken, as Python sees it.
fn dfsph_error(e: sph_core::reference::DfsphError) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

impl Solver {
    fn steps(&self) -> u64 {
        match self {
            Solver::Cpu(s) => s.steps(),
            Solver::Dfsph(s) => s.totals().steps,
            Solver::Gpu(g) => g.sim.steps(),
            Solver::GpuDfsph(g) => g.sim.totals().steps,
        }
    }
    fn params(&self) -> &SimParams {
        match self {
            Solver::Cpu(s) => s.params(),
            Solver::Dfsph(s) => s.params(),
            Solver::Gpu(g) => g.sim.params(),
            Solver::GpuDfsph(g) => g.sim.params(),
        }
    }
    fn derived(&self) -> &Derived {
        match self {
            Solver::Cpu(s) => s.derived(),
            Solver::Dfsph(s) => s.derived(),
            Solver::Gpu(g) => g.sim.derived(),
            Solver::GpuDfsph(g) => g.sim.derived(),
        }
    }
    fn len(&self) -> usize {
        match self {
            Solver::Cpu(s) => s.len(),
            Solver::Dfsph(s) => s.len(),
            Solver::Gpu(g) => g.sim.len(),
            Solver::GpuDfsph(g) => g.sim.len(),
        }
    }
    /// Steps taken between two checks for Ctrl-C.
    fn chunk(&self) -> u64 {
        match self {
            Solver::Cpu(_) | Solver::Dfsph(_) => {
                (CPU_CHUNK_WORK / self.len().max(1) as u64).clamp(1, CHUNK)
            }
            // A DFSPH step waits for its solves' read-backs: about a CPU step's wall time.
            Solver::GpuDfsph(_) => (CPU_CHUNK_WORK / self.len().max(1) as u64).clamp(1, CHUNK),
            Solver::Gpu(_) => CHUNK,
        }
    }
    fn step(&mut self, n: u64) -> PyResult<()> {
        match self {
            Solver::Cpu(s) => {
                s.run(n);
                Ok(())
            }
            Solver::Dfsph(s) => {
                for _ in 0..n {
                    s.step().map_err(dfsph_error)?;
                }
                Ok(())
            }
            Solver::Gpu(g) => g.step(n),
            Solver::GpuDfsph(g) => {
                for _ in 0..n {
                    g.sim.step(&g.ctx.device, &g.ctx.queue).map_err(gpu_error)?;
                }
                Ok(())
            }
        }
    }

    /// One DFSPH step toward `time` (CPU or GPU); `None` for the weakly compressible solver.
    fn dfsph_step_toward(&mut self, time: f64) -> Option<PyResult<()>> {
        match self {
            Solver::Dfsph(s) => Some(s.step_toward(time).map(|_| ()).map_err(dfsph_error)),
            Solver::GpuDfsph(g) => Some(
                g.sim
                    .step_toward(&g.ctx.device, &g.ctx.queue, time)
                    .map(|_| ())
                    .map_err(gpu_error),
            ),
            _ => None,
        }
    }

    /// DFSPH's own clock (CPU or GPU); `None` for the weakly compressible solver.
    fn dfsph_time(&self) -> Option<f64> {
        match self {
            Solver::Dfsph(s) => Some(s.time()),
            Solver::GpuDfsph(g) => Some(g.sim.time()),
            _ => None,
        }
    }
    fn columns(&self, order: Order) -> PyResult<Columns> {
        match self {
            Solver::Cpu(s) => Columns::of_cpu(s, order),
            Solver::Dfsph(_) | Solver::GpuDfsph(_) if order == Order::Storage => Err(value_error(
                "order 'storage' is the weakly compressible solver's; DFSPH gives its particles by id",
            )),
            Solver::Dfsph(s) => Columns::of_snapshot(&s.snapshot()),
            Solver::GpuDfsph(g) => Columns::of_snapshot(
                &g.sim
                    .simulation()
                    .read_particles(&g.ctx.device, &g.ctx.queue)
                    .map_err(gpu_error)?,
            ),
            Solver::Gpu(g) => {
                let raw = g
                    .sim
                    .read_raw(&g.ctx.device, &g.ctx.queue, ParticleBuffer::State)
                    .map_err(gpu_error)?;
                Columns::of_gpu(&raw, g.sim.derived().dt, order)
            }
        }
    }
    fn diagnostics(&self) -> PyResult<Diagnostics> {
        match self {
            Solver::Cpu(s) => Ok(s.diagnostics()),
            Solver::Dfsph(s) => Ok(s.diagnostics()),
            Solver::GpuDfsph(g) => g
                .sim
                .simulation()
                .diagnostics(&g.ctx.device, &g.ctx.queue)
                .map_err(gpu_error),
            Solver::Gpu(g) => g
                .sim
                .diagnostics(&g.ctx.device, &g.ctx.queue)
                .map_err(gpu_error),
        }
    }
    fn mesh(&mut self, params: &sph_core::surface::SurfaceParams) -> PyResult<Mesh> {
        match self {
            Solver::Cpu(s) => {
                let pos: Vec<Vec3> = s.raw().pos.iter().map(|&p| p.into()).collect();
                reconstruct(&pos, s.params().spacing, params).map_err(value_error)
            }
            Solver::Dfsph(s) => {
                reconstruct(&s.snapshot().pos, s.params().spacing, params).map_err(value_error)
            }
            Solver::Gpu(g) => {
                let (device, pipelines) = (&g.ctx.device, &g.pipelines);
                if g.surface.is_none() {
                    let surface_pipelines =
                        SurfacePipelines::new(device, pipelines).map_err(gpu_error)?;
                    g.surface = Some(GpuSurface::new(device, &surface_pipelines));
                }
                let surface = g.surface.as_mut().expect("made above");
                surface
                    .reconstruct_simulation(device, &g.ctx.queue, &g.sim, params)
                    .map_err(surface_error)
            }
            Solver::GpuDfsph(g) => {
                let (device, pipelines) = (&g.ctx.device, &g.pipelines);
                if g.surface.is_none() {
                    let surface_pipelines =
                        SurfacePipelines::new(device, pipelines).map_err(gpu_error)?;
                    g.surface = Some(GpuSurface::new(device, &surface_pipelines));
                }
                let surface = g.surface.as_mut().expect("made above");
                surface
                    .reconstruct_simulation(device, &g.ctx.queue, g.sim.simulation(), params)
                    .map_err(surface_error)
            }
        }
    }
}

/// A running simulation of a scene.
///
/// `backend`: "cpu" (the reference solver, all cores), "gpu" (sph-wgpu's compute passes on
/// the adapter named by `adapter` or `WGPU_ADAPTER_NAME`, else the best GPU, else a CPU
/// adapter such as lavapipe), or "auto" (a hardware GPU when wgpu finds one, else the CPU
/// reference, as `sph run` chooses). A bad scene or backend name raises `ValueError`, a
/// device that cannot be had `RuntimeError`.
#[pyclass(module = "sph", name = "Simulation")]
pub struct PySimulation {
    solver: Solver,
    scene: String,
    adapter: String,
}

impl PySimulation {
    fn notes(&self) -> Notes {
        Notes {
            scene: self.scene.clone(),
            backend: self.backend(),
            formulation: self.solver.params().formulation.name(),
            spacing: self.solver.params().spacing,
        }
    }

    fn make(scene: &Scene, kind: BackendKind, adapter: Option<&str>) -> PyResult<(Solver, String)> {
        if scene.params.solver == SolverKind::Dfsph {
            if let Some(ctx) = device::open(kind, adapter)? {
                let pipelines = Pipelines::new(&ctx.device).map_err(gpu_error)?;
                let dfsph = DfsphPipelines::new(&ctx.device).map_err(gpu_error)?;
                let mut sim = DfsphSimulation::new(&ctx.device, &pipelines, &dfsph, scene)
                    .map_err(gpu_error)?;
                sim.evaluate(&ctx.device, &ctx.queue).map_err(gpu_error)?;
                let adapter = sph_wgpu::context::describe(&ctx.info);
                let gpu = GpuDfsph {
                    ctx,
                    pipelines,
                    sim,
                    surface: None,
                };
                return Ok((Solver::GpuDfsph(Box::new(gpu)), adapter));
            }
            let solver = DfsphSolver::new(scene).map_err(value_error)?;
            return Ok((
                Solver::Dfsph(Box::new(solver)),
                sph_core::reference::describe_cpu(),
            ));
        }
        let Some(ctx) = device::open(kind, adapter)? else {
            let solver = CpuSolver::new(scene).map_err(value_error)?;
            return Ok((
                Solver::Cpu(Box::new(solver)),
                sph_core::reference::describe_cpu(),
            ));
        };
        let pipelines = Pipelines::new(&ctx.device).map_err(gpu_error)?;
        let sim = Simulation::new(&ctx.device, &pipelines, scene).map_err(gpu_error)?;
        let adapter = sph_wgpu::context::describe(&ctx.info);
        let gpu = Gpu {
            ctx,
            pipelines,
            sim,
            surface: None,
        };
        Ok((Solver::Gpu(Box::new(gpu)), adapter))
    }
}

#[pymethods]
impl PySimulation {
    /// A simulation of `scene` (see the class's documentation).
    #[new]
    #[pyo3(signature = (scene, backend = "auto", adapter = None))]
    fn new(
        py: Python<'_>,
        scene: &PyScene,
        backend: &str,
        adapter: Option<&str>,
    ) -> PyResult<Self> {
        let kind = BackendKind::parse(backend)?;
        let scene = &scene.scene;
        let (solver, adapter) = py.detach(|| Self::make(scene, kind, adapter))?;
        Ok(Self {
            solver,
            scene: scene.name.clone(),
            adapter,
        })
    }

    /// Advances `n` time steps (the GIL is released meanwhile; Ctrl-C stops between chunks
    /// of steps, after whole steps, with `KeyboardInterrupt`).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        if n > MAX_TOTAL_STEPS {
            return Err(value_error(format!(
                "{n} steps is more than the limit of {MAX_TOTAL_STEPS} steps of one run"
            )));
        }
        let mut left = n;
        let chunk = self.solver.chunk();
        while left > 0 {
            let k = left.min(chunk);
            let solver = &mut self.solver;
            py.detach(|| solver.step(k))?;
            py.check_signals()?;
            left -= k;
        }
        Ok(())
    }

    /// Steps until the simulated time reaches `time` \[s\] (the first step count whose time
    /// is at least `time`; with DFSPH, the step that would pass it shortened to end there);
    /// returns the steps taken (0 when it is already there).
    fn advance_to(&mut self, py: Python<'_>, time: f64) -> PyResult<u64> {
        if !(time.is_finite() && time >= 0.0) {
            return Err(value_error(format!(
                "time must be a finite number of seconds ≥ 0, got {time}"
            )));
        }
        let chunk = self.solver.chunk();
        if self.solver.dfsph_time().is_some() {
            let solver = &mut self.solver;
            let mut taken = 0;
            while solver.dfsph_time().is_some_and(|t| t < time) {
                taken += py.detach(|| -> PyResult<u64> {
                    let mut k = 0;
                    while k < chunk && solver.dfsph_time().is_some_and(|t| t < time) {
                        solver.dfsph_step_toward(time).expect("a DFSPH solver")?;
                        k += 1;
                    }
                    Ok(k)
                })?;
                py.check_signals()?;
            }
            return Ok(taken);
        }
        let dt = self.solver.derived().dt as f64;
        let mut target = (time / dt).ceil();
        if target > MAX_TOTAL_STEPS as f64 {
            return Err(value_error(format!(
                "reaching t = {time} s takes {target:e} steps of dt = {dt:e} s, more than the limit of {MAX_TOTAL_STEPS}"
            )));
        }
        // Rounding in time/dt: make target·dt ≥ time hold as `time` computes it.
        while target * dt < time {
            target += 1.0;
        }
        let n = (target as u64).saturating_sub(self.solver.steps());
        self.step(py, n)?;
        Ok(n)
    }

    /// The particles now, read back once into NumPy arrays (one per field). `order`: "id"
    /// (row i is particle i) or "storage" (the solver's cell-sorted order, with `id`).
    #[pyo3(signature = (order = "id"))]
    fn particles(&self, py: Python<'_>, order: &str) -> PyResult<Particles> {
        let order = Order::parse(order)?;
        let solver = &self.solver;
        let columns = py.detach(|| solver.columns(order))?;
        Particles::new(py, columns, self.time(), self.steps(), self.notes())
    }

    /// Positions now \[m\], shape (N, 3), by particle id (`particles().position`).
    fn positions(&self, py: Python<'_>) -> PyResult<Py<numpy::PyArray2<f32>>> {
        Ok(self.particles(py, "id")?.position)
    }

    /// Energies, momentum, speed, density range and the guards now (on the GPU: reduced on
    /// the GPU, in float32), with `time` and `steps`.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let solver = &self.solver;
        let d = py.detach(|| solver.diagnostics())?;
        let out = PyDict::new(py);
        out.set_item("time", self.time())?;
        out.set_item("steps", self.steps())?;
        out.set_item("particles", d.particles)?;
        out.set_item("kinetic_energy", d.kinetic_energy)?;
        out.set_item("potential_energy", d.potential_energy)?;
        out.set_item("internal_energy", d.internal_energy)?;
        out.set_item("momentum", d.momentum.to_array())?;
        out.set_item("momentum_scale", d.momentum_scale)?;
        out.set_item("angular_momentum", d.angular_momentum.to_array())?;
        out.set_item("v_max", d.v_max)?;
        out.set_item("density_min", d.density_min)?;
        out.set_item("density_mean", d.density_mean)?;
        out.set_item("density_max", d.density_max)?;
        out.set_item("outside_box", d.outside_box)?;
        out.set_item("on_wall", d.on_wall)?;
        out.set_item("non_finite", d.non_finite)?;
        Ok(out)
    }

    /// The fluid's surface now: on the GPU backend meshed on the GPU from the simulation's
    /// own particle buffer, on the CPU by the reference mesher. `radius` and `cell` are in
    /// spacings, `iso` the level of the normalised field, `kernel` "isotropic" or
    /// "anisotropic" (see `sph.reconstruct`).
    #[pyo3(signature = (radius = 2.5, cell = 0.5, iso = 0.5, kernel = "isotropic"))]
    fn mesh(
        &mut self,
        py: Python<'_>,
        radius: f32,
        cell: f32,
        iso: f32,
        kernel: &str,
    ) -> PyResult<PyMesh> {
        let params = surface_params(radius, cell, iso, kernel)?;
        let solver = &mut self.solver;
        let mesh = py.detach(|| solver.mesh(&params))?;
        let comments = vec![
            format!("scene {}", self.scene),
            format!("step {}", self.steps()),
            format!("time {} s", self.time()),
            format!("backend {}", self.backend()),
            format!("spacing {} m", self.solver.params().spacing),
        ];
        PyMesh::new(py, mesh, comments)
    }

    /// Writes the particles now to `path` (PLY, VTK or XYZ by `format` or the extension; see
    /// `Particles.write`).
    #[pyo3(signature = (path, format = None))]
    fn write_frame(&self, py: Python<'_>, path: PathBuf, format: Option<&str>) -> PyResult<()> {
        self.particles(py, "id")?.write(py, path, format)
    }

    /// "cpu" or "gpu": what runs the steps.
    #[getter]
    fn backend(&self) -> &'static str {
        match self.solver {
            Solver::Cpu(_) | Solver::Dfsph(_) => "cpu",
            Solver::Gpu(_) | Solver::GpuDfsph(_) => "gpu",
        }
    }

    /// The GPU adapter (name, backend, type, driver), or the CPU and its thread count.
    #[getter]
    fn adapter(&self) -> &str {
        &self.adapter
    }

    /// The scene's name.
    #[getter]
    fn scene(&self) -> &str {
        &self.scene
    }

    /// Simulated time \[s\] (steps · dt; DFSPH's steps summed).
    #[getter]
    fn time(&self) -> f64 {
        self.solver
            .dfsph_time()
            .unwrap_or_else(|| self.solver.steps() as f64 * self.solver.derived().dt as f64)
    }

    /// The pressure solver: "wcsph" or "dfsph".
    #[getter]
    fn solver(&self) -> &'static str {
        self.solver.params().solver.name()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.solver.steps()
    }

    /// The time step \[s\] (DFSPH: the last step's, or the first's before any).
    #[getter]
    fn dt(&self) -> f32 {
        match &self.solver {
            Solver::Dfsph(s) => s.dt(),
            Solver::GpuDfsph(g) => g.sim.dt(),
            _ => self.solver.derived().dt,
        }
    }

    /// Particle mass \[kg\].
    #[getter]
    fn mass(&self) -> f32 {
        self.solver.derived().mass
    }

    /// Sound speed √k \[m/s\].
    #[getter]
    fn sound_speed(&self) -> f32 {
        self.solver.derived().sound_speed
    }

    /// Lattice spacing Δx \[m\].
    #[getter]
    fn spacing(&self) -> f32 {
        self.solver.params().spacing
    }

    /// Smoothing length h \[m\].
    #[getter]
    fn h(&self) -> f32 {
        self.solver.params().h
    }

    /// Rest density ρ0 \[kg/m³\].
    #[getter]
    fn rest_density(&self) -> f32 {
        self.solver.params().rest_density
    }

    /// Number of particles.
    fn __len__(&self) -> usize {
        self.solver.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({:?}, backend={:?}, particles={}, steps={}, time={} s)",
            self.scene,
            self.backend(),
            self.solver.len(),
            self.steps(),
            self.time()
        )
    }
}
