//! The CPU solver: the stage twins of [`super`] in step order over its own arrays.

use super::boundary::{
    boundary_density, boundary_forces, boundary_particle_density, boundary_reaction, keep_out,
    BodyForce, Boundary,
};
use super::{density, forces, hash, integrate, ranges, reorder, scan, scatter, Constants};
use crate::diagnostics::Diagnostics;
use crate::grid::{CellIndex, Grid};
use crate::params::{Derived, SimParams, Solver};
use crate::scene::{InitialParticle, Scene, SceneError, SceneGeometry};
use glam::{Vec3, Vec3A};
use std::time::{Duration, Instant};

/// Wall-clock time spent in each pass since the solver was made (`sort` is the scan, scatter
/// and ranges twins together).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CpuPassTimes {
    /// Leapfrog and walls.
    pub integrate: Duration,
    /// Cell hash and histogram.
    pub hash: Duration,
    /// Scan, scatter and ranges.
    pub sort: Duration,
    /// Gathering particles into cell order.
    pub reorder: Duration,
    /// Density and pressure sums.
    pub density: Duration,
    /// Force sums.
    pub forces: Duration,
}

impl CpuPassTimes {
    /// (name, time) of every pass, in step order.
    pub fn named(&self) -> [(&'static str, Duration); 6] {
        [
            ("integrate", self.integrate),
            ("hash", self.hash),
            ("sort", self.sort),
            ("reorder", self.reorder),
            ("density", self.density),
            ("forces", self.forces),
        ]
    }
}

/// The solver's arrays in storage (cell-sorted) order.
#[derive(Clone, Copy, Debug)]
pub struct RawState<'a> {
    /// Positions x^n \[m\].
    pub pos: &'a [Vec3A],
    /// Half-step velocities v^{n−½} \[m/s\].
    pub vel_half: &'a [Vec3A],
    /// Accelerations a^n \[m/s²\].
    pub acc: &'a [Vec3A],
    /// Densities ρ^n \[kg/m³\].
    pub density: &'a [f32],
    /// Pressures p^n \[Pa\].
    pub pressure: &'a [f32],
    /// Neighbour counts.
    pub neighbours: &'a [u32],
    /// Scene index of the particle in each slot.
    pub id: &'a [u32],
    /// First slot of each cell.
    pub cell_start: &'a [u32],
    /// One past the last slot of each cell.
    pub cell_end: &'a [u32],
}

/// Particle state ordered by particle id, at the solver's current time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSnapshot {
    /// Positions x^n \[m\].
    pub pos: Vec<Vec3>,
    /// Velocities v^n = v^{n−½} + ½ a^n Δt \[m/s\].
    pub vel: Vec<Vec3>,
    /// Densities \[kg/m³\].
    pub density: Vec<f32>,
    /// Pressures \[Pa\].
    pub pressure: Vec<f32>,
    /// Neighbour counts (particles closer than h, self excluded).
    pub neighbours: Vec<u32>,
}

impl ParticleSnapshot {
    /// Mean neighbour count (0 for no particles).
    pub fn mean_neighbours(&self) -> f64 {
        self.neighbours.iter().map(|&k| k as f64).sum::<f64>() / self.neighbours.len().max(1) as f64
    }

    /// `n` particles at the origin, at rest, of zero density and pressure, with no neighbours.
    pub fn zeroed(n: usize) -> Self {
        Self {
            pos: vec![Vec3::ZERO; n],
            vel: vec![Vec3::ZERO; n],
            density: vec![0.0; n],
            pressure: vec![0.0; n],
            neighbours: vec![0; n],
        }
    }
}

/// The CPU reference solver. Particles are stored in cell-sorted order; `id` maps a storage
/// slot to the particle's index in the scene.
pub struct CpuSolver {
    params: SimParams,
    derived: Derived,
    constants: Constants,
    grid: Grid,
    index: CellIndex,
    hashes: Vec<u32>,
    counts: Vec<u32>,
    /// Positions x^n, sorted order.
    pub(crate) pos: Vec<Vec3A>,
    /// Half-step velocities v^{n−½}.
    pub(crate) vel: Vec<Vec3A>,
    /// Accelerations a^n.
    pub(crate) acc: Vec<Vec3A>,
    pub(crate) density: Vec<f32>,
    pub(crate) pressure: Vec<f32>,
    pub(crate) neighbours: Vec<u32>,
    pub(crate) id: Vec<u32>,
    scratch_v3: Vec<Vec3A>,
    scratch_u32: Vec<u32>,
    /// The obstacles' boundary particles; `None` without obstacles (then no boundary
    /// arithmetic runs at all).
    boundary: Option<Boundary>,
    /// Per slot, whether a boundary particle was within h at the last density pass.
    near_boundary: Vec<bool>,
    /// Particles [`keep_out`] put back out of a body since the start.
    kept_out: u64,
    steps: u64,
    times: CpuPassTimes,
}

impl CpuSolver {
    /// A solver for a scene.
    pub fn new(scene: &Scene) -> Result<Self, SceneError> {
        scene
            .params
            .check_solver(Solver::Wcsph, "CpuSolver")
            .map_err(|source| SceneError::Params {
                scene: scene.name.clone(),
                source,
            })?;
        let geometry = scene.geometry()?;
        let particles = scene.particles_in(&geometry)?;
        let derived = scene.derive(&particles)?;
        let boundary = Boundary::for_fluid(&scene.params, &derived, &geometry, particles.len())
            .map_err(|source| SceneError::Params {
                scene: scene.name.clone(),
                source,
            })?;
        Ok(Self::with_derived(
            scene.params,
            derived,
            &particles,
            boundary,
        ))
    }

    /// A solver for given particles among the obstacles of `geometry` (from
    /// [`Scene::geometry`]; the particles should keep out of them, as
    /// [`Scene::particles_in`] makes them).
    pub fn with_geometry(
        params: SimParams,
        particles: &[InitialParticle],
        geometry: &SceneGeometry,
    ) -> Result<Self, crate::ParamError> {
        params.check_solver(Solver::Wcsph, "CpuSolver")?;
        let derived = params.derive_for(particles)?;
        let boundary = Boundary::for_fluid(&params, &derived, geometry, particles.len())?;
        Ok(Self::with_derived(params, derived, particles, boundary))
    }

    /// A solver for given particles.
    pub fn from_particles(
        params: SimParams,
        particles: &[InitialParticle],
    ) -> Result<Self, crate::ParamError> {
        params.check_solver(Solver::Wcsph, "CpuSolver")?;
        let derived = params.derive_for(particles)?;
        Ok(Self::with_derived(params, derived, particles, None))
    }

    fn with_derived(
        params: SimParams,
        derived: Derived,
        particles: &[InitialParticle],
        boundary: Option<Boundary>,
    ) -> Self {
        let n = particles.len();
        let mut s = Self {
            params,
            derived,
            constants: Constants::new(&params, derived.mass),
            grid: Grid::for_particles(params.box_min, params.box_max, params.h, n),
            index: CellIndex::default(),
            hashes: Vec::with_capacity(n),
            counts: Vec::new(),
            pos: particles.iter().map(|q| q.pos.into()).collect(),
            vel: particles.iter().map(|q| q.vel.into()).collect(),
            acc: vec![Vec3A::ZERO; n],
            density: vec![0.0; n],
            pressure: vec![0.0; n],
            neighbours: vec![0; n],
            id: (0..n as u32).collect(),
            scratch_v3: Vec::with_capacity(n),
            scratch_u32: Vec::with_capacity(n),
            near_boundary: if boundary.is_some() {
                vec![false; n]
            } else {
                Vec::new()
            },
            boundary,
            kept_out: 0,
            steps: 0,
            times: CpuPassTimes::default(),
        };
        s.sort_and_evaluate();
        // Leapfrog start: v^{−½} = v⁰ − ½ a⁰ Δt, so that positions are second-order exact.
        let half = 0.5 * s.derived.dt;
        for (v, a) in s.vel.iter_mut().zip(&s.acc) {
            *v -= *a * half;
        }
        s
    }

    /// Hash, sort, reorder, then density and forces at the current positions.
    fn sort_and_evaluate(&mut self) {
        let t = Instant::now();
        hash(&self.grid, &self.pos, &mut self.hashes);
        hash::count(&self.hashes, self.grid.num_cells(), &mut self.counts);
        let t = self.lap(t, |p| &mut p.hash);
        let index = &mut self.index;
        scan(&self.counts, &mut index.cell_start);
        scatter(&self.hashes, &index.cell_start, &mut index.order);
        ranges(&index.cell_start, &self.counts, &mut index.cell_end);
        let t = self.lap(t, |p| &mut p.sort);
        let order = &self.index.order;
        for arr in [&mut self.pos, &mut self.vel] {
            reorder(order, arr, &mut self.scratch_v3);
            std::mem::swap(arr, &mut self.scratch_v3);
        }
        reorder(order, &self.id, &mut self.scratch_u32);
        std::mem::swap(&mut self.id, &mut self.scratch_u32);
        // The index now describes storage order: identity within each cell range.
        let t = self.lap(t, |p| &mut p.reorder);
        density(
            &self.constants,
            &self.grid,
            &self.index,
            &self.pos,
            &mut self.density,
            &mut self.pressure,
            &mut self.neighbours,
        );
        if let Some(b) = &self.boundary {
            boundary_density(
                &self.constants,
                &self.grid,
                b,
                &self.pos,
                &mut self.density,
                &mut self.pressure,
                &mut self.near_boundary,
            );
        }
        if let Some(b) = &mut self.boundary {
            boundary_particle_density(&self.constants, &self.grid, &self.index, b, &self.pos);
        }
        let t = self.lap(t, |p| &mut p.density);
        forces(
            &self.constants,
            &self.grid,
            &self.index,
            &self.pos,
            &self.vel,
            &self.density,
            &self.pressure,
            &mut self.acc,
        );
        if let Some(b) = &mut self.boundary {
            boundary_forces(
                &self.constants,
                &self.grid,
                b,
                &self.pos,
                &self.vel,
                &self.density,
                &self.pressure,
                &mut self.acc,
            );
            boundary_reaction(
                &self.constants,
                &self.grid,
                &self.index,
                b,
                &self.pos,
                &self.vel,
                &self.density,
                &self.pressure,
            );
        }
        self.lap(t, |p| &mut p.forces);
    }

    fn lap(
        &mut self,
        since: Instant,
        pass: impl FnOnce(&mut CpuPassTimes) -> &mut Duration,
    ) -> Instant {
        let now = Instant::now();
        *pass(&mut self.times) += now - since;
        now
    }

    /// Advances one time step Δt.
    pub fn step(&mut self) {
        let t = Instant::now();
        integrate(
            &self.constants,
            self.derived.dt,
            &mut self.pos,
            &mut self.vel,
            &self.acc,
        );
        if let Some(b) = &mut self.boundary {
            // Moving bodies to t^{n+1}, where the drift has put the fluid.
            let t = (self.steps + 1) as f64 * self.derived.dt as f64;
            b.move_to(&self.constants, &self.grid, t);
            let moved = keep_out(
                &self.constants,
                b,
                &self.near_boundary,
                &mut self.pos,
                &mut self.vel,
            );
            self.kept_out += moved as u64;
        }
        self.lap(t, |p| &mut p.integrate);
        self.sort_and_evaluate();
        self.steps += 1;
    }

    /// Advances `steps` time steps.
    pub fn run(&mut self, steps: u64) {
        for _ in 0..steps {
            self.step();
        }
    }

    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// The derived values (mass, sound speed, Δt, …).
    pub fn derived(&self) -> &Derived {
        &self.derived
    }
    /// The neighbour grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    /// Always false: a solver holds at least one particle.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.derived.dt as f64
    }
    /// Time spent per pass.
    pub fn pass_times(&self) -> &CpuPassTimes {
        &self.times
    }
    /// The obstacles' boundary particles (`None` for a scene without obstacles).
    pub fn boundary(&self) -> Option<&Boundary> {
        self.boundary.as_ref()
    }
    /// The force of the fluid on each obstacle (pressure and friction) at the current time,
    /// in the scene's obstacle order; empty without obstacles.
    pub fn obstacle_forces(&self) -> Vec<BodyForce> {
        self.boundary
            .as_ref()
            .map_or_else(Vec::new, Boundary::body_forces)
    }
    /// Per storage slot, whether a boundary particle was within h at the last density
    /// evaluation (what [`keep_out`] reads; empty without obstacles).
    pub fn near_boundary(&self) -> &[bool] {
        &self.near_boundary
    }
    /// How many times a step carried a particle into an obstacle (or out of a container) and
    /// the guard put it back on the surface, since the start.
    pub fn kept_out(&self) -> u64 {
        self.kept_out
    }
    /// Mean neighbour count.
    pub fn mean_neighbours(&self) -> f64 {
        self.neighbours.iter().map(|&n| n as f64).sum::<f64>() / self.len() as f64
    }

    /// v^n = v^{n−½} + ½ a^n Δt for every slot (storage order).
    fn velocity_now(&self) -> Vec<Vec3A> {
        let half = 0.5 * self.derived.dt;
        self.vel
            .iter()
            .zip(&self.acc)
            .map(|(v, a)| *v + *a * half)
            .collect()
    }

    /// The particles, ordered by id.
    pub fn snapshot(&self) -> ParticleSnapshot {
        let n = self.len();
        let vnow = self.velocity_now();
        let mut s = ParticleSnapshot::zeroed(n);
        for (k, &id) in self.id.iter().enumerate() {
            let i = id as usize;
            s.pos[i] = self.pos[k].into();
            s.vel[i] = vnow[k].into();
            s.density[i] = self.density[k];
            s.pressure[i] = self.pressure[k];
            s.neighbours[i] = self.neighbours[k];
        }
        s
    }

    /// Raw state in storage (cell-sorted) order, what a GPU pass is compared with.
    pub fn raw(&self) -> RawState<'_> {
        RawState {
            pos: &self.pos,
            vel_half: &self.vel,
            acc: &self.acc,
            density: &self.density,
            pressure: &self.pressure,
            neighbours: &self.neighbours,
            id: &self.id,
            cell_start: &self.index.cell_start,
            cell_end: &self.index.cell_end,
        }
    }

    /// Energy, momentum, density range and the guards at the current time.
    pub fn diagnostics(&self) -> Diagnostics {
        let vnow = self.velocity_now();
        Diagnostics::compute(
            &self.params,
            self.derived.mass,
            &self.pos,
            &vnow,
            &self.density,
        )
    }
}
