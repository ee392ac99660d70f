//! The CPU DFSPH solver (Bender & Koschier, "Divergence-free smoothed particle
//! hydrodynamics", SCA 2015, and "Divergence-free SPH for incompressible and viscous fluids",
//! TVCG 2017): the stage twins of [`super`] in step order over its own arrays. One step:
//!
//! 1. the divergence solve ([`Solve::Divergence`]) at the start-of-step positions, densities
//!    and factors: [`dfsph_rate()`] and [`dfsph_kick()`] alternate (a projected Jacobi
//!    iteration on the pressure values σ ≥ 0) until the mean compression
//!    rate times Δt is within `divergence_tolerance` of ρ0 (warm started from half the last
//!    step's total, as SPlisHSPlasH does);
//! 2. the non-pressure accelerations a = g + viscosity ([`dfsph_forces`], the `forces`
//!    stage's viscosity and gravity over the stored pairs);
//! 3. the CFL time step Δt = λ h / max|v + a Δt_prev|, capped by `dt_max` and the viscous
//!    and force limits of the weakly compressible solver, which explicit viscosity and gravity
//!    still need; a step below `dt_min` stops the run ([`DfsphError::Diverged`]);
//! 4. v* = v + Δt a, then the constant-density solve ([`Solve::Density`]) on v* until the mean
//!    predicted compression is within `density_tolerance` of ρ0, at least `min_iterations`
//!    (warm started from the last step's total);
//! 5. x += Δt v* with the walls ([`integrate_one`] with no acceleration);
//! 6. hash, sort, reorder ([`hash()`], [`sort()`]: count, scan, scatter, ranges; [`reorder()`]), then
//!    in one search the densities and the neighbour pairs with their m ∇W
//!    ([`dfsph_pairs()`], read by every pass after it), then the factors
//!    ([`dfsph_factor()`]) at the new positions.
//!
//! The walls are the mirrors of the weakly compressible solver ([`super::walls`]): a ghost
//! carries the density, σ and (free-slip) velocity of the particle it mirrors in the pressure
//! solves, and the no-slip velocity in the viscosity, as before.
//!
//! Mesh obstacles are the weakly compressible solver's boundary particles
//! ([`super::boundary`]) in the pressure solves as [`super::dfsph_boundary`] describes: after
//! the search, ρ_i += Σ_b Ψ_b W_ib and the boundary pairs; after the forces the friction's
//! reaction on the bodies, after the density solve the pressure's; after the drift the moving
//! bodies to the new time ([`Boundary::move_to`]) and [`keep_out`]. A scene without obstacles
//! runs none of it (bit for bit as before).

use super::boundary::{boundary_density, keep_out, BodyForce, Boundary};
use super::dfsph_boundary::{
    dfsph_boundary_pairs, dfsph_friction_reaction, dfsph_pressure_reaction,
};
use super::dfsph_pairs::dfsph_forces;
use super::dfsph_pairs::Pairs;
use super::dfsph_rate::Solve;
use super::{
    dfsph_factor, dfsph_kick, dfsph_pairs, dfsph_rate, dfsph_reduce, hash, integrate_one, reorder,
    sort, Constants, ParticleSnapshot, MIN_CHUNK,
};
use crate::diagnostics::Diagnostics;
use crate::grid::{CellIndex, Grid};
use crate::params::{Derived, DfsphParams, SimParams, Solver};
use crate::scene::{InitialParticle, Scene, SceneError};
use glam::Vec3A;
use rayon::prelude::*;
use std::time::{Duration, Instant};
use thiserror::Error;

/// What one DFSPH step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DfsphStep {
    /// The step's Δt \[s\].
    pub dt: f32,
    /// Iterations of the divergence solve (0 when it is off).
    pub divergence_iterations: u32,
    /// The mean compression rate reached, times Δt, over ρ0.
    pub divergence_error: f32,
    /// Iterations of the constant-density solve.
    pub density_iterations: u32,
    /// The mean predicted compression (ρ* − ρ0)⁺/ρ0 reached.
    pub density_error: f32,
}

/// A DFSPH step that cannot be taken.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum DfsphError {
    /// The CFL step fell below `dt_min`: the fluid moves faster than any sound step allows.
    #[error("DFSPH diverged at step {step} (t = {time:.4} s): the fastest particle moves at {v_max:.3e} m/s, so the CFL step {dt:.3e} s is below dfsph.dt_min = {dt_min:.1e} s")]
    Diverged {
        /// The step that could not be taken.
        step: u64,
        /// Simulated time \[s\].
        time: f64,
        /// The fastest speed \[m/s\].
        v_max: f32,
        /// The step the CFL condition gives \[s\].
        dt: f32,
        /// The floor \[s\].
        dt_min: f32,
    },
}

/// Running totals of the steps taken, for the summaries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DfsphTotals {
    /// Steps taken.
    pub steps: u64,
    /// Smallest Δt \[s\] (infinite before the first step).
    pub dt_min: f32,
    /// Largest Δt \[s\].
    pub dt_max: f32,
    /// Iterations of the divergence solve, summed.
    pub divergence_iterations: u64,
    /// Iterations of the constant-density solve, summed.
    pub density_iterations: u64,
    /// Steps whose density solve stopped at `max_iterations` unconverged.
    pub density_unconverged: u64,
    /// Steps whose divergence solve stopped at `max_iterations` unconverged.
    pub divergence_unconverged: u64,
    /// The largest density error any step ended with.
    pub density_error_max: f32,
}

impl DfsphTotals {
    /// Counts one step (the CPU and GPU solvers both keep their totals so).
    pub fn add(&mut self, s: &DfsphStep) {
        self.steps += 1;
        self.dt_min = self.dt_min.min(s.dt);
        self.dt_max = self.dt_max.max(s.dt);
        self.divergence_iterations += s.divergence_iterations as u64;
        self.density_iterations += s.density_iterations as u64;
        self.density_error_max = self.density_error_max.max(s.density_error);
    }
}

/// Wall-clock time per pass since the solver was made.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DfsphPassTimes {
    /// Hash, sort and reorder.
    pub sort: Duration,
    /// Densities and factors.
    pub density_factor: Duration,
    /// The divergence solve.
    pub divergence: Duration,
    /// Non-pressure accelerations.
    pub forces: Duration,
    /// The constant-density solve.
    pub density_solve: Duration,
    /// Drift and walls.
    pub integrate: Duration,
}

/// The CPU DFSPH solver. Particles are stored in cell-sorted order; `id` maps a storage slot
/// to the particle's index in the scene.
pub struct DfsphSolver {
    params: SimParams,
    dfsph: DfsphParams,
    derived: Derived,
    constants: Constants,
    grid: Grid,
    index: CellIndex,
    hashes: Vec<u32>,
    counts: Vec<u32>,
    pos: Vec<Vec3A>,
    vel: Vec<Vec3A>,
    vel_scratch: Vec<Vec3A>,
    acc: Vec<Vec3A>,
    density: Vec<f32>,
    neighbours: Vec<u32>,
    full_neighbours: Vec<u32>,
    factor: Vec<f32>,
    /// The step's neighbour pairs with their m ∇W.
    pairs: Pairs,
    /// One iteration's change of the pressure values (what the kick applies).
    delta: Vec<f32>,
    share: Vec<f32>,
    /// The density solve's σ summed over the last step's iterations (warm start, pressure).
    kappa: Vec<f32>,
    /// The divergence solve's σ summed over the last step's iterations (warm start).
    kappa_v: Vec<f32>,
    /// The warm start applied this solve.
    applied: Vec<f32>,
    /// The whole σ of the last step (warm starts and iterations of both solves): its pressure.
    pressure_sigma: Vec<f32>,
    id: Vec<u32>,
    scratch_v3: Vec<Vec3A>,
    scratch_f32: Vec<f32>,
    scratch_u32: Vec<u32>,
    min_neighbours: u32,
    dt: f32,
    dt_cap: f32,
    /// The next step's Δt limit: `dt_cap`, lowered while the density solves need more than
    /// `target_iterations` ([`DfsphParams::next_dt_limit`]).
    dt_limit: f32,
    time: f64,
    last: DfsphStep,
    totals: DfsphTotals,
    times: DfsphPassTimes,
    /// The obstacles' boundary particles; `None` without obstacles (then no boundary
    /// arithmetic runs at all).
    boundary: Option<Boundary>,
    /// Per slot, whether a boundary particle was within h at the last search (what
    /// [`keep_out`] reads; empty without obstacles).
    near_boundary: Vec<bool>,
    /// Per slot, the σ the step's solves applied over their Δt² (κ_i/ρ_i), what the bodies'
    /// pressure reaction reads (empty without obstacles).
    boundary_coefficient: Vec<f32>,
    /// Scratch for the pressure [`boundary_density`] writes (DFSPH has no equation of state).
    eos_scratch: Vec<f32>,
    /// Particles [`keep_out`] put back out of a body since the start.
    kept_out: u64,
}

/// Lattice neighbours within h of a particle inside the fluid at rest (self excluded).
fn lattice_neighbours(h: f32, spacing: f32) -> u32 {
    let r = (h / spacing) as f64;
    let k = r.ceil() as i64;
    let mut n = 0;
    for x in -k..=k {
        for y in -k..=k {
            for z in -k..=k {
                let d2 = (x * x + y * y + z * z) as f64;
                if d2 > 0.0 && d2 < r * r {
                    n += 1;
                }
            }
        }
    }
    n
}

/// The divergence solve's surface threshold: 3/4 of the lattice neighbours within h
/// (SPlisHSPlasH's 20 of the 26 at h = 2 Δx). A particle with fewer (ghosts included) is
/// not held back by the divergence solve.
pub fn surface_threshold(h: f32, spacing: f32) -> u32 {
    (0.75 * lattice_neighbours(h, spacing) as f32) as u32
}

/// The largest Δt a DFSPH step may take \[s\]: `dt_max` capped by the weakly compressible
/// solver's viscous and force limits, which explicit viscosity and gravity still need.
pub fn dt_cap(dfsph: &DfsphParams, derived: &Derived) -> f32 {
    dfsph
        .dt_max
        .min(derived.limits.viscous)
        .min(derived.limits.force)
}

impl DfsphSolver {
    /// A solver for a scene with `params.solver` = `dfsph` (its `params.dfsph` settings).
    pub fn new(scene: &Scene) -> Result<Self, SceneError> {
        scene
            .params
            .check_solver(Solver::Dfsph, "DfsphSolver")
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
        geometry: &crate::scene::SceneGeometry,
    ) -> Result<Self, crate::ParamError> {
        params.check_solver(Solver::Dfsph, "DfsphSolver")?;
        let derived = params.derive_for(particles)?;
        let boundary = Boundary::for_fluid(&params, &derived, geometry, particles.len())?;
        Ok(Self::with_derived(params, derived, particles, boundary))
    }

    /// A solver for given particles.
    pub fn from_particles(
        params: SimParams,
        particles: &[InitialParticle],
    ) -> Result<Self, crate::ParamError> {
        params.check_solver(Solver::Dfsph, "DfsphSolver")?;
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
        // Per-slot boundary arrays only where there are obstacles.
        let m = if boundary.is_some() { n } else { 0 };
        let dfsph = params.dfsph;
        let dt_cap = dt_cap(&dfsph, &derived);
        let mut s = Self {
            params,
            dfsph,
            derived,
            constants: Constants::new(&params, derived.mass),
            grid: Grid::for_particles(params.box_min, params.box_max, params.h, n),
            index: CellIndex::default(),
            hashes: Vec::with_capacity(n),
            counts: Vec::new(),
            pos: particles.iter().map(|q| q.pos.into()).collect(),
            vel: particles.iter().map(|q| q.vel.into()).collect(),
            vel_scratch: vec![Vec3A::ZERO; n],
            acc: vec![Vec3A::ZERO; n],
            density: vec![0.0; n],
            neighbours: vec![0; n],
            full_neighbours: vec![0; n],
            factor: vec![0.0; n],
            pairs: Pairs::default(),
            delta: vec![0.0; n],
            share: vec![0.0; n],
            kappa: vec![0.0; n],
            kappa_v: vec![0.0; n],
            applied: vec![0.0; n],
            pressure_sigma: vec![0.0; n],
            id: (0..n as u32).collect(),
            scratch_v3: Vec::with_capacity(n),
            scratch_f32: Vec::with_capacity(n),
            scratch_u32: Vec::with_capacity(n),
            min_neighbours: surface_threshold(params.h, params.spacing),
            dt: dt_cap,
            dt_cap,
            dt_limit: dt_cap,
            time: 0.0,
            last: DfsphStep::default(),
            totals: DfsphTotals {
                dt_min: f32::INFINITY,
                ..Default::default()
            },
            times: DfsphPassTimes::default(),
            near_boundary: vec![false; m],
            boundary_coefficient: vec![0.0; m],
            eos_scratch: vec![0.0; m],
            boundary,
            kept_out: 0,
        };
        s.sort_and_evaluate();
        // The first step's CFL step from the initial speeds (and gravity over dt_cap).
        let g = s.constants.gravity;
        let v_max = s.max_speed(|v| v + g * dt_cap);
        s.dt = dfsph.cfl_dt(params.h, v_max, dt_cap);
        s
    }

    fn max_speed(&self, f: impl Fn(Vec3A) -> Vec3A + Sync) -> f32 {
        self.vel
            .par_iter()
            .map(|&v| f(v).length())
            .reduce(|| 0.0, f32::max)
    }

    /// Hash, sort, reorder (the per-particle arrays that outlive a step go along), then the
    /// densities and factors.
    fn sort_and_evaluate(&mut self) {
        let t = Instant::now();
        hash(&self.grid, &self.pos, &mut self.hashes);
        sort(
            &self.hashes,
            self.grid.num_cells(),
            &mut self.index,
            &mut self.counts,
        );
        let order = &self.index.order;
        for arr in [&mut self.pos, &mut self.vel] {
            reorder(order, arr, &mut self.scratch_v3);
            std::mem::swap(arr, &mut self.scratch_v3);
        }
        for arr in [&mut self.kappa, &mut self.kappa_v, &mut self.pressure_sigma] {
            reorder(order, arr, &mut self.scratch_f32);
            std::mem::swap(arr, &mut self.scratch_f32);
        }
        reorder(order, &self.id, &mut self.scratch_u32);
        std::mem::swap(&mut self.id, &mut self.scratch_u32);
        let t = lap(t, &mut self.times.sort);
        dfsph_pairs(
            &self.constants,
            &self.grid,
            &self.index,
            &self.pos,
            &mut self.pairs,
            &mut self.density,
            &mut self.neighbours,
        );
        if let Some(b) = &self.boundary {
            boundary_density(
                &self.constants,
                &self.grid,
                b,
                &self.pos,
                &mut self.density,
                &mut self.eos_scratch,
                &mut self.near_boundary,
            );
            dfsph_boundary_pairs(&self.constants, &self.grid, b, &self.pos, &mut self.pairs);
        }
        dfsph_factor(
            &self.constants,
            &self.pairs,
            &mut self.factor,
            &mut self.full_neighbours,
        );
        lap(t, &mut self.times.density_factor);
    }

    /// Mean of the error shares, summed as the GPU sums them ([`dfsph_reduce::mean`]).
    fn mean_share(&self) -> f32 {
        dfsph_reduce::mean(&self.share)
    }

    /// One pressure iteration's velocity update from `self.delta`.
    fn kick(&mut self, dt: f32) {
        dfsph_kick(
            &self.pairs,
            dt,
            &self.delta,
            &self.vel,
            &mut self.vel_scratch,
        );
        std::mem::swap(&mut self.vel, &mut self.vel_scratch);
    }

    /// Computes δ and the mean error at the current velocities.
    fn rate(&mut self, dt: f32, solve: Solve) -> f32 {
        dfsph_rate(
            &self.constants,
            &self.pairs,
            solve,
            dt,
            self.min_neighbours,
            &self.vel,
            &self.density,
            &self.factor,
            &self.full_neighbours,
            &mut self.delta,
            &mut self.share,
        );
        self.mean_share()
    }

    /// A warm start, then iterations until the tolerance (at least `min` of them).
    /// Returns (iterations, error reached, converged).
    ///
    /// The warm start applies a fraction (`divergence_warm_start`, `density_warm_start`) of the
    /// last step's iterations' total to the particles that are compressed now (as
    /// SPlisHSPlasH does); the new total is of this step's iterations only, so that a warm
    /// start never feeds itself.
    fn solve(&mut self, dt: f32, solve: Solve) -> (u32, f32, bool) {
        let (warm, tolerance, min) = match solve {
            Solve::Divergence => (
                self.dfsph.divergence_warm_start,
                self.dfsph.divergence_tolerance,
                1,
            ),
            Solve::Density => (
                self.dfsph.density_warm_start,
                self.dfsph.density_tolerance,
                self.dfsph.min_iterations,
            ),
        };
        let sums = match solve {
            Solve::Divergence => &mut self.kappa_v,
            Solve::Density => &mut self.kappa,
        };
        if warm == 0.0 {
            // No warm start: the last totals are only cleared (and no rate pass is spent on
            // finding the particles compressed now).
            sums.fill(0.0);
            self.applied.fill(0.0);
        } else {
            self.rate(dt, solve);
            let sums = match solve {
                Solve::Divergence => &mut self.kappa_v,
                Solve::Density => &mut self.kappa,
            };
            for ((d, k), applied) in self
                .delta
                .iter_mut()
                .zip(sums.iter_mut())
                .zip(self.applied.iter_mut())
            {
                *d = if *d > 0.0 { *k * warm } else { 0.0 };
                *applied = *d;
                *k = 0.0;
            }
            // Also when no δ is set (a kick of zeros leaves every velocity as it was), as
            // the GPU records it without knowing.
            self.kick(dt);
        }
        let mut error = self.rate(dt, solve);
        let mut iterations = 0;
        while (iterations < min || error > tolerance) && iterations < self.dfsph.max_iterations {
            self.kick(dt);
            let sums = match solve {
                Solve::Divergence => &mut self.kappa_v,
                Solve::Density => &mut self.kappa,
            };
            sums.par_iter_mut()
                .zip(self.delta.par_iter())
                .with_min_len(MIN_CHUNK)
                .for_each(|(k, d)| *k += d);
            iterations += 1;
            error = self.rate(dt, solve);
        }
        // The step's pressure value: warm start and iterations of both solves (the divergence
        // solve runs first and starts the sum).
        let first = solve == Solve::Divergence || !self.dfsph.divergence;
        let sums = match solve {
            Solve::Divergence => &self.kappa_v,
            Solve::Density => &self.kappa,
        };
        self.pressure_sigma
            .par_iter_mut()
            .zip(sums.par_iter().zip(self.applied.par_iter()))
            .with_min_len(MIN_CHUNK)
            .for_each(|(p, (k, a))| *p = if first { k + a } else { *p + k + a });
        if self.boundary.is_some() {
            // What the bodies' pressure reaction reads: this solve's σ over its Δt².
            let inv_dt2 = 1.0 / (dt * dt);
            self.boundary_coefficient
                .par_iter_mut()
                .zip(sums.par_iter().zip(self.applied.par_iter()))
                .with_min_len(MIN_CHUNK)
                .for_each(|(q, (k, a))| {
                    let own = (k + a) * inv_dt2;
                    *q = if first { own } else { *q + own };
                });
        }
        (iterations, error, error <= tolerance)
    }

    /// Advances one step of the CFL-adaptive Δt.
    pub fn step(&mut self) -> Result<DfsphStep, DfsphError> {
        self.step_bounded(None)
    }

    /// Advances one step of the CFL-adaptive Δt that ends at `end` \[s\] when the CFL step
    /// reaches it ([`frame_dt`]: frames end exactly at their times).
    pub fn step_toward(&mut self, end: f64) -> Result<DfsphStep, DfsphError> {
        self.step_bounded(Some(end))
    }

    fn step_bounded(&mut self, end: Option<f64>) -> Result<DfsphStep, DfsphError> {
        let mut report = DfsphStep::default();
        let t = Instant::now();
        if self.dfsph.divergence {
            let (it, err, ok) = self.solve(self.dt, Solve::Divergence);
            report.divergence_iterations = it;
            report.divergence_error = err;
            self.totals.divergence_unconverged += u64::from(!ok);
        }
        let t = lap(t, &mut self.times.divergence);
        dfsph_forces(
            &self.constants,
            &self.pairs,
            &self.vel,
            &self.density,
            &mut self.acc,
        );
        if let Some(b) = &mut self.boundary {
            dfsph_friction_reaction(
                &self.constants,
                &self.grid,
                &self.index,
                b,
                &self.pos,
                &self.vel,
                &self.density,
            );
        }
        let t = lap(t, &mut self.times.forces);
        let dt_prev = self.dt;
        let v_max = self
            .vel
            .par_iter()
            .zip(self.acc.par_iter())
            .map(|(&v, &a)| (v + a * dt_prev).length())
            .reduce(|| 0.0, f32::max);
        let cfl = self.dfsph.cfl_dt(self.params.h, v_max, self.dt_limit);
        if cfl.is_nan() || cfl < self.dfsph.dt_min {
            return Err(DfsphError::Diverged {
                step: self.totals.steps,
                time: self.time,
                v_max,
                dt: cfl,
                dt_min: self.dfsph.dt_min,
            });
        }
        let remaining = frame_remaining(end, self.time);
        let dt = remaining.map_or(cfl, |r| frame_dt(cfl, r));
        self.dt = dt;
        report.dt = dt;
        self.vel
            .par_iter_mut()
            .zip(self.acc.par_iter())
            .with_min_len(MIN_CHUNK)
            .for_each(|(v, &a)| *v += a * dt);
        let (it, err, ok) = self.solve(dt, Solve::Density);
        report.density_iterations = it;
        report.density_error = err;
        self.totals.density_unconverged += u64::from(!ok);
        self.dt_limit = self.dfsph.next_dt_limit(self.dt_limit, it, self.dt_cap);
        if let Some(b) = &mut self.boundary {
            dfsph_pressure_reaction(
                &self.constants,
                &self.grid,
                &self.index,
                b,
                &self.pos,
                &self.boundary_coefficient,
            );
        }
        let t = lap(t, &mut self.times.density_solve);
        let c = self.constants;
        self.pos
            .par_iter_mut()
            .zip(self.vel.par_iter_mut())
            .with_min_len(MIN_CHUNK)
            .for_each(|(x, v)| (*x, *v) = integrate_one(&c, dt, *x, *v, Vec3A::ZERO));
        let time = time_after(self.time, dt, end, remaining);
        if let Some(b) = &mut self.boundary {
            // Moving bodies to t^{n+1}, where the drift has put the fluid; then the guard.
            b.move_to(&self.constants, &self.grid, time);
            let moved = keep_out(
                &self.constants,
                b,
                &self.near_boundary,
                &mut self.pos,
                &mut self.vel,
            );
            self.kept_out += moved as u64;
        }
        lap(t, &mut self.times.integrate);
        self.sort_and_evaluate();
        self.time = time;
        self.totals.add(&report);
        self.last = report;
        Ok(report)
    }

    /// Steps until the simulated time is `t` \[s\], the last step ending exactly there.
    pub fn run_until(&mut self, t: f64) -> Result<(), DfsphError> {
        while self.time < t {
            self.step_toward(t)?;
        }
        Ok(())
    }

    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// The derived values (mass, the weakly compressible Δt and limits, …).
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
    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The Δt of the last step (before the first: of the first) \[s\].
    pub fn dt(&self) -> f32 {
        self.dt
    }
    /// The largest Δt any step may take \[s\]: `dt_max` capped by the viscous and force limits.
    pub fn dt_cap(&self) -> f32 {
        self.dt_cap
    }
    /// The next step's Δt limit \[s\]: [`Self::dt_cap`] unless recent density solves needed
    /// more than `target_iterations` ([`DfsphParams::next_dt_limit`]).
    pub fn dt_limit(&self) -> f32 {
        self.dt_limit
    }
    /// What the last step did.
    pub fn last_step(&self) -> DfsphStep {
        self.last
    }
    /// Totals over the steps taken.
    pub fn totals(&self) -> &DfsphTotals {
        &self.totals
    }
    /// Time spent per pass.
    pub fn pass_times(&self) -> &DfsphPassTimes {
        &self.times
    }
    /// The divergence solve's surface threshold: a particle with fewer neighbours (ghosts
    /// included) is not held back by it.
    pub fn min_neighbours(&self) -> u32 {
        self.min_neighbours
    }

    /// The obstacles' boundary particles (`None` for a scene without obstacles).
    pub fn boundary(&self) -> Option<&Boundary> {
        self.boundary.as_ref()
    }
    /// The force of the fluid on each obstacle (pressure over the last step's solves and
    /// friction) in the scene's obstacle order; empty without obstacles.
    pub fn obstacle_forces(&self) -> Vec<BodyForce> {
        self.boundary
            .as_ref()
            .map_or_else(Vec::new, Boundary::body_forces)
    }
    /// Per storage slot, whether a boundary particle was within h at the last search (what
    /// [`keep_out`] reads; empty without obstacles).
    pub fn near_boundary(&self) -> &[bool] {
        &self.near_boundary
    }
    /// How many times a step carried a particle into an obstacle (or out of a container) and
    /// the guard put it back on the surface, since the start.
    pub fn kept_out(&self) -> u64 {
        self.kept_out
    }

    /// The particles, ordered by id. Pressure is p_i = κ_i ρ_i with κ_i/ρ_i = Σδ_i/Δt², the
    /// pressure whose gradient the two solves applied over the last step.
    pub fn snapshot(&self) -> ParticleSnapshot {
        let n = self.len();
        let mut s = ParticleSnapshot::zeroed(n);
        let inv_dt2 = 1.0 / (self.dt * self.dt);
        for (k, &id) in self.id.iter().enumerate() {
            let i = id as usize;
            s.pos[i] = self.pos[k].into();
            s.vel[i] = self.vel[k].into();
            s.density[i] = self.density[k];
            s.pressure[i] = self.pressure_sigma[k] * inv_dt2 * self.density[k] * self.density[k];
            s.neighbours[i] = self.neighbours[k];
        }
        s
    }

    /// Energy, momentum, density range and the guards at the current time.
    pub fn diagnostics(&self) -> Diagnostics {
        Diagnostics::compute(
            &self.params,
            self.derived.mass,
            &self.pos,
            &self.vel,
            &self.density,
        )
    }
}

/// The rest of the frame \[s\] for a step at `time` toward `end`, in f32 as the step takes it;
/// `None` when there is no (finite) end ahead, and the CFL step is taken whole.
pub fn frame_remaining(end: Option<f64>, time: f64) -> Option<f32> {
    end.filter(|e| e.is_finite())
        .map(|e| (e - time) as f32)
        .filter(|&r| r > 0.0)
}

/// The simulated time after a step of `dt` from `time`: the frame's end exactly when the step
/// was cut to it (`dt` is the `remaining` of [`frame_remaining`]), else `time + dt`.
pub fn time_after(time: f64, dt: f32, end: Option<f64>, remaining: Option<f32>) -> f64 {
    match (end, remaining) {
        (Some(e), Some(r)) if dt == r => e,
        _ => time + dt as f64,
    }
}

/// The Δt of a step toward a frame's end `remaining` \[s\] away when the CFL condition allows
/// `cfl`: the rest of the frame when it fits, half of it when it would leave less than a CFL
/// step after this one (no sliver of a step at the frame's end), else `cfl`. The GPU's
/// `dfsph_check` stage chooses alike.
pub fn frame_dt(cfl: f32, remaining: f32) -> f32 {
    if remaining <= cfl {
        remaining
    } else if remaining < 2.0 * cfl {
        0.5 * remaining
    } else {
        cfl
    }
}

fn lap(since: Instant, total: &mut Duration) -> Instant {
    let now = Instant::now();
    *total += now - since;
    now
}
