//! Boundaries from triangle meshes as boundary particles (Akinci et al. 2012, "Versatile
//! rigid-fluid coupling for incompressible SPH"), in the CPU reference's weakly compressible
//! solver. The box's mirror walls ([`super::walls`]) stay as they are; these terms are added
//! only when a scene has obstacles, so a scene without them runs bit for bit as before.
//!
//! - **Particles**: each obstacle's surface sampled at the fluid spacing Δx
//!   ([`crate::geometry::sample_surface_inset`]: vertices, edges, triangle rows), moved
//!   [`INSET_SPACINGS`] = ½ Δx behind the surface, static, sorted once by the fluid grid's cell
//!   hash into their own [`CellIndex`] (built once: the fluid's 27-cell search finds them
//!   through the same hash). Behind the surface, because the fluid's lattice starts ½ Δx in
//!   front of it: a boundary particle then sits where a mirror wall's first ghost row does, Δx
//!   from the first fluid row.
//! - **Volume**: Akinci's V_b = 1 / Σ_b' W(x_b − x_b') (all boundary particles, itself
//!   included), normalised so that a flat wall sampled at Δx stands for one lattice row of
//!   fluid: Ψ_b = m Σ_plane / Σ_b' W, with m the fluid mass and Σ_plane = [`plane_sum`] the
//!   sum of a flat square lattice at Δx (Ψ_b = m there; crowded samples, at edges and on thin
//!   triangles, weigh less). Why not Akinci's plain ρ0 V_b on the surface: worked out for a
//!   flat wall (Wendland C2, h = 2Δx), ρ0 V_b is 1.29 Δx³ ρ0 against a lattice row's 0.97, and
//!   with the samples on the surface a first fluid row at ½ Δx gets 1.51 ρ0; the fluid then
//!   stands off about Δx, inflating a body by ½ Δx per face (+46% buoyancy on the 8 × 6 × 6
//!   spacing box of the tests), and the stiff fluid is thrown off the surface at the start
//!   (measured: a resting pool reached v_max = 3 √(g H)).
//! - **Density**: ρ_i += Σ_b Ψ_b W_ib; and each boundary particle's own density
//!   ρ_b = ρ_b,static + Σ_i m W_bi, its static part ρ0 less the share of the fluid's first row
//!   on a flat wall at rest ([`row_sum`]), so that such a wall's particle is at ρ0 there and
//!   its pressure p_b (the fluid's equation of state) follows the fluid's in front of it.
//! - **Pressure**: a_i += −Σ_b Ψ_b (p_i/ρ_i² + p_b/ρ_b²) ∇W_ib, the gradient of the energy
//!   Σ_i m e(ρ_i) + Σ_b Ψ_b e(ρ_b): symmetric like a mirror ghost's term, and conservative.
//!   Measured against the alternatives on the resting pool of the tests: Akinci's one-sided
//!   −Ψ_b p_i/ρ_i² ∇W (conservative, but a one-row wall holds at most 1.76× the pull of the
//!   fluid's half-space, so the first row nestles in: buoyancy 0.80 ρ0 g V, the samples
//!   reached and crossed) and "pressure mirroring" 2 p_i/ρ_i² (not an energy's gradient: the
//!   pool gained energy up to v_max = 1.2 √(g H) in 1 s); this one gives 1.03 ρ0 g V.
//! - **Friction** (with `no_slip`): the fluid's own viscosity term with the boundary particle
//!   as a neighbour of volume V_b moving with the body (zero for a static one):
//!   a_i += μ 45/(π h⁶) Σ_b V_b (v_b − v_i)(h − r)/ρ_i. Akinci couple friction through Ψ_b in
//!   the same way (their artificial-viscosity form is replaced here by the viscosity law the
//!   fluid already uses).
//! - **Force on the body**: the opposite of the fluid's accelerations from its particles times
//!   the fluid mass, evaluated pair by pair from the boundary's side with the same function
//!   (so action and reaction are the same numbers), summed per body in f64 in storage order.
//! - **Motion** (kinematic, [`crate::geometry::Motion`]): each step [`Boundary::move_to`]
//!   puts a moving body's particles at pose(t) of their places at t = 0 and gives them the
//!   body's velocity there, both from t itself (nothing accumulates), then sorts all boundary
//!   particles by cell again. The velocity enters the friction term above (v_b − v_i). The
//!   pressure term has no velocity in it (Akinci's neither: their pressure force is a
//!   function of positions and densities only); the motion enters it through the moved
//!   positions, in the fluid's and the boundary particles' densities. Ψ_b depends only on the
//!   distances between boundary particles: a rigid motion keeps those within a body, so Ψ_b
//!   is recomputed each step only where a moving body shares the scene with another body
//!   (whose particles it may approach). [`keep_out`] tests a moving body's mesh at its pose
//!   and reflects the fluid's velocity relative to the body's.

use super::{hash, reorder, sort, Constants, MIN_CHUNK};
use crate::geometry::sample_surface_inset;
use crate::geometry::{MeshQuery, Motion, Pose};
use crate::grid::{for_each_candidate, CellIndex, Grid};
use crate::scene::{FluidSide, SceneGeometry};
use glam::{DVec3, Vec3A};
use rayon::prelude::*;

/// The boundary particles of a scene's obstacles, in cell order.
#[derive(Clone, Debug)]
pub struct Boundary {
    /// Positions \[m\].
    pub pos: Vec<Vec3A>,
    /// Velocities \[m/s\] (zero for a static body).
    pub vel: Vec<Vec3A>,
    /// Positions at t = 0 \[m\], what a moving body's particles are placed from.
    pub rest: Vec<Vec3A>,
    /// Ψ_b = ρ0 V_b \[kg\].
    pub psi: Vec<f32>,
    /// The static part of each particle's density: ρ0 less the share of the fluid's first row
    /// on a flat wall at rest, so that such a wall's particle is at ρ0 there \[kg/m³\].
    pub static_density: Vec<f32>,
    /// Density at the last evaluation: the static part and Σ_i m W_bi \[kg/m³\].
    pub density: Vec<f32>,
    /// Pressure of the density by the fluid's equation of state \[Pa\].
    pub pressure: Vec<f32>,
    /// The obstacle each particle samples (its index in the scene).
    pub body: Vec<u32>,
    /// Cell ranges of the particles over the fluid's grid.
    pub index: CellIndex,
    /// Number of obstacles.
    pub bodies: usize,
    /// Per particle, the pressure force of the fluid on it at the last evaluation \[N\].
    pub pressure_force: Vec<Vec3A>,
    /// Per particle, the friction force of the fluid on it at the last evaluation \[N\].
    pub friction_force: Vec<Vec3A>,
    /// Each obstacle's inside test (at t = 0), and the fluid's side of it, for [`keep_out`].
    pub meshes: Vec<(MeshQuery, FluidSide)>,
    /// Each obstacle's motion (`None`: static).
    pub motions: Vec<Option<Motion>>,
    /// Each obstacle's pose at [`Boundary::time`].
    pub poses: Vec<Pose>,
    /// The time the particles are placed at \[s\].
    pub time: f64,
    /// The sampling spacing \[m\] (for Ψ_b).
    spacing: f32,
    /// Whether Ψ_b must be recomputed after a move: a body moves and another is there.
    volumes_move: bool,
    /// Scratch for the cell sort.
    hashes: Vec<u32>,
    counts: Vec<u32>,
}

/// The force of the fluid on one obstacle \[N\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyForce {
    /// From the pressure terms.
    pub pressure: DVec3,
    /// From the friction (viscosity) terms.
    pub friction: DVec3,
}

impl BodyForce {
    /// Pressure and friction together.
    pub fn total(&self) -> DVec3 {
        self.pressure + self.friction
    }
}

/// Too many boundary particles for the limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooManyBoundaryParticles {
    /// How many were made before stopping.
    pub count: usize,
    /// The limit.
    pub limit: usize,
}

impl Boundary {
    /// Samples the obstacles of `geometry` at `spacing` (at most `limit` particles in all),
    /// sorts them over `grid` and computes their volumes.
    pub fn new(
        c: &Constants,
        grid: &Grid,
        geometry: &SceneGeometry,
        spacing: f32,
        limit: usize,
    ) -> Result<Self, TooManyBoundaryParticles> {
        let mut pos: Vec<Vec3A> = Vec::new();
        let mut body: Vec<u32> = Vec::new();
        for (k, (m, side)) in geometry.obstacles.iter().enumerate() {
            let left = limit.saturating_sub(pos.len());
            // Behind the surface as the fluid sees it: into a body, out of a container.
            let inset = match side {
                FluidSide::Outside => INSET_SPACINGS * spacing,
                FluidSide::Inside => -INSET_SPACINGS * spacing,
            };
            let samples =
                sample_surface_inset(&m.mesh, &m.query, spacing, inset, left).map_err(|count| {
                    TooManyBoundaryParticles {
                        count: pos.len() + count,
                        limit,
                    }
                })?;
            body.extend(std::iter::repeat_n(k as u32, samples.len()));
            pos.extend(samples.into_iter().map(Vec3A::from));
        }
        let (mut hashes, mut counts, mut index) = (Vec::new(), Vec::new(), CellIndex::default());
        sort_by_cell(grid, &pos, &mut hashes, &mut counts, &mut index);
        let mut sorted = Vec::new();
        reorder(&index.order, &pos, &mut sorted);
        let mut sorted_body = Vec::new();
        reorder(&index.order, &body, &mut sorted_body);
        let n = sorted.len();
        let motions: Vec<Option<Motion>> =
            geometry.obstacles.iter().map(|(m, _)| m.motion).collect();
        let moving = motions.iter().filter(|m| m.is_some()).count();
        let mut b = Self {
            rest: sorted.clone(),
            pos: sorted,
            vel: vec![Vec3A::ZERO; n],
            psi: vec![0.0; n],
            static_density: vec![0.0; n],
            density: vec![c.rest_density; n],
            pressure: vec![0.0; n],
            body: sorted_body,
            index,
            bodies: geometry.obstacles.len(),
            pressure_force: vec![Vec3A::ZERO; n],
            friction_force: vec![Vec3A::ZERO; n],
            meshes: geometry
                .obstacles
                .iter()
                .map(|(m, side)| (m.query.clone(), *side))
                .collect(),
            poses: vec![Pose::IDENTITY; motions.len()],
            volumes_move: moving > 0 && motions.len() > 1,
            motions,
            time: 0.0,
            spacing,
            hashes,
            counts,
        };
        b.place_moving(0.0);
        b.compute_volumes(c, grid, spacing);
        Ok(b)
    }

    /// The boundary particles of `geometry`'s obstacles for a fluid of `n` particles (over its
    /// grid, at most `params.max_particles` of them); `None` without obstacles. Both CPU
    /// solvers make theirs here.
    pub fn for_fluid(
        params: &crate::params::SimParams,
        derived: &crate::params::Derived,
        geometry: &SceneGeometry,
        n: usize,
    ) -> Result<Option<Self>, crate::ParamError> {
        if geometry.no_obstacles() {
            return Ok(None);
        }
        let c = Constants::new(params, derived.mass);
        let grid = Grid::for_particles(params.box_min, params.box_max, params.h, n);
        let limit = params.max_particles as usize;
        Self::new(&c, &grid, geometry, params.spacing, limit)
            .map(Some)
            .map_err(|e| crate::ParamError::TooManyParticles {
                count: e.count as u64,
                max: e.limit as u64,
            })
    }

    /// Whether a body moves.
    pub fn is_moving(&self) -> bool {
        self.motions.iter().any(Option::is_some)
    }

    /// Places the moving bodies' particles at time `t` (from their places at t = 0, and
    /// their velocities there), sorts all particles by cell again and, where another body
    /// is there, recomputes Ψ_b. Nothing for static bodies.
    pub fn move_to(&mut self, c: &Constants, grid: &Grid, t: f64) {
        if !self.is_moving() {
            return;
        }
        self.place_moving(t);
        sort_by_cell(
            grid,
            &self.pos,
            &mut self.hashes,
            &mut self.counts,
            &mut self.index,
        );
        let order = &self.index.order;
        let mut v3 = Vec::with_capacity(self.pos.len());
        // The forces go along: the DFSPH step reads them after its move (the weakly
        // compressible step recomputes them after it).
        for arr in [
            &mut self.pos,
            &mut self.vel,
            &mut self.rest,
            &mut self.pressure_force,
            &mut self.friction_force,
        ] {
            reorder(order, arr, &mut v3);
            std::mem::swap(arr, &mut v3);
        }
        let mut f = Vec::with_capacity(self.pos.len());
        for arr in [&mut self.psi, &mut self.static_density] {
            reorder(order, arr, &mut f);
            std::mem::swap(arr, &mut f);
        }
        let mut u = Vec::with_capacity(self.pos.len());
        reorder(order, &self.body, &mut u);
        self.body = u;
        if self.volumes_move {
            self.compute_volumes(c, grid, self.spacing);
        }
    }

    /// Positions and velocities of the moving bodies' particles at `t`, in place.
    fn place_moving(&mut self, t: f64) {
        self.time = t;
        for (pose, m) in self.poses.iter_mut().zip(&self.motions) {
            *pose = m.map_or(Pose::IDENTITY, |m| m.pose(t));
        }
        let (poses, motions, body) = (&self.poses, &self.motions, &self.body);
        self.pos
            .par_iter_mut()
            .zip(self.vel.par_iter_mut())
            .zip(self.rest.par_iter())
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(k, ((x, v), x0))| {
                let b = body[k] as usize;
                if let Some(m) = motions[b] {
                    let now = poses[b].apply((*x0).into());
                    *x = now.into();
                    *v = m.velocity(now, t).into();
                }
            });
    }

    /// Number of boundary particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Ψ_b = m Σ_plane / Σ_b' W(x_b − x_b').
    fn compute_volumes(&mut self, c: &Constants, grid: &Grid, spacing: f32) {
        let scale = c.mass * plane_sum(c, spacing);
        boundary_volume(c, grid, &self.index, &self.pos, scale, &mut self.psi);
        // The static part: at rest on a flat wall the fluid's first row is Δx in front of a
        // boundary particle (farther rows are past h = 2Δx), and its density is then ρ0.
        let row = c.mass * row_sum(c, spacing);
        self.static_density.fill(c.rest_density - row);
    }

    /// Boundary particles per obstacle.
    pub fn counts(&self) -> Vec<usize> {
        let mut out = vec![0; self.bodies];
        for &b in &self.body {
            out[b as usize] += 1;
        }
        out
    }

    /// The force of the fluid on each obstacle at the last evaluation, summed in storage
    /// order in f64.
    pub fn body_forces(&self) -> Vec<BodyForce> {
        let mut out = vec![BodyForce::default(); self.bodies];
        for ((&b, p), f) in self
            .body
            .iter()
            .zip(&self.pressure_force)
            .zip(&self.friction_force)
        {
            let o = &mut out[b as usize];
            o.pressure += p.as_dvec3();
            o.friction += f.as_dvec3();
        }
        out
    }
}

/// The cell order of boundary particles at `pos` over the fluid's grid (`hashes`, `counts`:
/// scratch), into `index`: the one place the boundary meets the grid's sort.
fn sort_by_cell(
    grid: &Grid,
    pos: &[Vec3A],
    hashes: &mut Vec<u32>,
    counts: &mut Vec<u32>,
    index: &mut CellIndex,
) {
    hash(grid, pos, hashes);
    sort(hashes, grid.num_cells(), index, counts);
}

/// How far behind the surface the boundary particles sit, in spacings.
pub const INSET_SPACINGS: f32 = 0.5;

/// Σ W over a square lattice of pitch `spacing` in a plane, about one of its points (itself
/// included): Σ_b' W of a flat wall's boundary particle.
pub fn plane_sum(c: &Constants, spacing: f32) -> f32 {
    let reach = (c.kernels.h / spacing).ceil() as i32;
    let mut sum = 0.0f32;
    for i in -reach..=reach {
        for k in -reach..=reach {
            let r2 = ((i * i + k * k) as f32) * spacing * spacing;
            if r2 < c.kernels.h2 {
                sum += c.kernels.density(r2);
            }
        }
    }
    sum
}

/// Σ W over a square lattice of pitch `spacing` in a plane one `spacing` away (a flat wall's
/// particle's share from the fluid's first row).
pub fn row_sum(c: &Constants, spacing: f32) -> f32 {
    let reach = (c.kernels.h / spacing).ceil() as i32;
    let mut sum = 0.0f32;
    for i in -reach..=reach {
        for k in -reach..=reach {
            let r2 = ((i * i + k * k + 1) as f32) * spacing * spacing;
            if r2 < c.kernels.h2 {
                sum += c.kernels.density(r2);
            }
        }
    }
    sum
}

/// Each boundary particle's Ψ_b = `scale` / Σ_b' W(x_b − x_b') over the boundary particles at
/// `pos` (`index` their cell ranges, itself included), `scale` = m Σ_plane: at the start, and
/// after each move where a moving body shares the scene with another.
pub fn boundary_volume(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    pos: &[Vec3A],
    scale: f32,
    psi: &mut [f32],
) {
    psi.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(b, psi)| {
            let xb = pos[b];
            let mut sum = 0.0f32;
            for_each_candidate(grid, index, grid.cell_of(xb.into()), |k| {
                let r2 = (xb - pos[k]).length_squared();
                if r2 < c.kernels.h2 {
                    sum += c.kernels.density(r2);
                }
            });
            *psi = scale / sum;
        });
}

/// Each boundary particle's density (its static part and Σ_i m W_bi over the fluid, `index`
/// its cell ranges) and pressure.
pub fn boundary_particle_density(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    boundary: &mut Boundary,
    pos: &[Vec3A],
) {
    let (bpos, stat) = (&boundary.pos, &boundary.static_density);
    boundary
        .density
        .par_iter_mut()
        .zip(boundary.pressure.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(b, (rho, p))| {
            let xb = bpos[b];
            let mut sum = 0.0f32;
            for_each_candidate(grid, index, grid.cell_of(xb.into()), |i| {
                let r2 = (xb - pos[i]).length_squared();
                if r2 < c.kernels.h2 {
                    sum += c.kernels.density(r2);
                }
            });
            *rho = stat[b] + c.mass * sum;
            *p = c.pressure(*rho);
        });
}

/// The accelerations (pressure, friction) of fluid particle i from boundary particle b at
/// r = x_i − x_b (r² < h²), of volume-mass `psi` and velocity `vb`.
#[inline]
#[allow(clippy::too_many_arguments)]
fn pair(
    c: &Constants,
    r: Vec3A,
    r2: f32,
    vi: Vec3A,
    rhoi: f32,
    pi: f32,
    psi: f32,
    vb: Vec3A,
    (rhob, pb): (f32, f32),
) -> (Vec3A, Vec3A) {
    let len = r2.sqrt();
    let pressure = pressure_pair(c, r, len, psi, pi / (rhoi * rhoi) + pb / (rhob * rhob));
    let friction = friction_pair(c, len, vi, rhoi, psi, vb);
    (pressure, friction)
}

/// The pressure acceleration of fluid particle i from boundary particle b at r = x_i − x_b
/// (|r| = `len` < h) of volume-mass `psi`: −Ψ_b `coefficient` ∇W_ib, where `coefficient` is
/// p_i/ρ_i² + p_b/ρ_b² for the weakly compressible solver and the fluid particle's own
/// κ_i/ρ_i for DFSPH (its pressure solves' σ over Δt², [`super::dfsph_boundary`]).
#[inline]
pub(crate) fn pressure_pair(
    c: &Constants,
    r: Vec3A,
    len: f32,
    psi: f32,
    coefficient: f32,
) -> Vec3A {
    if len > 0.0 {
        r * (psi * coefficient * c.kernels.gradient_factor(len))
    } else {
        Vec3A::ZERO
    }
}

/// The friction acceleration of fluid particle i (velocity `vi`, density `rhoi`) from a
/// boundary particle at distance `len` < h of volume-mass `psi` moving at `vb` (zero without
/// `no_slip`): the fluid's viscosity term with the boundary particle as a neighbour.
#[inline]
pub(crate) fn friction_pair(
    c: &Constants,
    len: f32,
    vi: Vec3A,
    rhoi: f32,
    psi: f32,
    vb: Vec3A,
) -> Vec3A {
    if c.no_slip {
        // viscosity_coef is m μ 45/(π h⁶); the boundary's share is Ψ_b in place of m and
        // ρ0 in place of ρ_j.
        (vb - vi)
            * (c.viscosity_coef / c.mass
                * psi
                * c.kernels.viscosity_factor(len, rhoi, c.rest_density))
    } else {
        Vec3A::ZERO
    }
}

/// Adds the boundary's share to every fluid particle's density and recomputes its pressure;
/// `near` says which particles have a boundary particle within h.
pub fn boundary_density(
    c: &Constants,
    grid: &Grid,
    boundary: &Boundary,
    pos: &[Vec3A],
    density: &mut [f32],
    pressure: &mut [f32],
    near: &mut [bool],
) {
    density
        .par_iter_mut()
        .zip(pressure.par_iter_mut())
        .zip(near.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, ((rho, p), close))| {
            let xi = pos[i];
            let mut sum = 0.0f32;
            for_each_candidate(grid, &boundary.index, grid.cell_of(xi.into()), |b| {
                let r2 = (xi - boundary.pos[b]).length_squared();
                if r2 < c.kernels.h2 {
                    sum += boundary.psi[b] * c.kernels.density(r2);
                }
            });
            *close = sum > 0.0;
            if sum > 0.0 {
                *rho += sum;
                *p = c.pressure(*rho);
            }
        });
}

/// The obstacles' twin of the box walls in [`super::integrate()`]: a fluid particle near a
/// boundary (`near`) that the step carried into an obstacle, or out of a container, is put
/// back on the surface at its closest point, its velocity into the body reversed and scaled
/// by the restitution. Rare (the boundary's pressure keeps the fluid off), and what makes
/// "no particle inside a body" hold at every step, as the walls do for the box. Returns how
/// many particles it moved.
pub fn keep_out(
    c: &Constants,
    boundary: &Boundary,
    near: &[bool],
    pos: &mut [Vec3A],
    vel: &mut [Vec3A],
) -> usize {
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(near.par_iter())
        .with_min_len(MIN_CHUNK)
        .map(|((x, v), &close)| {
            if !close {
                return 0;
            }
            let mut moved = 0;
            for (k, (q, side)) in boundary.meshes.iter().enumerate() {
                // A moving body is tested where the particle was on it at t = 0.
                let pose = &boundary.poses[k];
                let p = pose.invert(glam::Vec3::from(*x));
                let (lo, hi) = q.bounds();
                if *side == FluidSide::Outside && (p.cmplt(lo).any() || p.cmpgt(hi).any()) {
                    continue;
                }
                let cl = q.closest(p);
                let wrong = match side {
                    FluidSide::Outside => cl.inside,
                    FluidSide::Inside => !cl.inside,
                };
                if !wrong || cl.distance == 0.0 {
                    continue;
                }
                let (point, n, to) = exit(c, q, pose, p, cl);
                let n = Vec3A::from(n);
                *x = Vec3A::from(to);
                // The velocity relative to the body's surface there is reflected.
                let vb = boundary.motions[k].map_or(Vec3A::ZERO, |m| {
                    Vec3A::from(m.velocity(point, boundary.time))
                });
                let vn = (*v - vb).dot(n);
                if vn < 0.0 {
                    *v -= n * (vn * (1.0 + c.restitution));
                }
                moved = 1;
            }
            moved
        })
        .sum()
}

/// Where a particle that a step carried through a body's surface (at `p`, in the body's
/// frame at t = 0, `cl` its closest surface point) goes back out: the surface point, the
/// outward normal for the fluid there and the place it is put, in the scene's frame. The
/// place is off the surface along the normal by the overshoot times the restitution (at
/// most h/2). Where that is outside the box (the closest face lies on a box wall: a body
/// standing on the floor), the nearest exit along the six axis directions that stays in the
/// box instead; where none does, the place clamped into the box.
fn exit(
    c: &Constants,
    q: &MeshQuery,
    pose: &Pose,
    p: glam::Vec3,
    cl: crate::geometry::query::Closest,
) -> (glam::Vec3, glam::Vec3, glam::Vec3) {
    let (lo, hi) = (glam::Vec3::from(c.box_min), glam::Vec3::from(c.box_max));
    let in_box = |x: glam::Vec3| x.cmpge(lo).all() && x.cmple(hi).all();
    let off = |depth: f32| (depth * c.restitution).min(0.5 * c.kernels.h);
    // The outward normal for the fluid: from the particle to its closest point.
    let n = pose.rotate((cl.point - p) / cl.distance);
    let point = pose.apply(cl.point);
    let to = point + n * off(cl.distance);
    if in_box(to) {
        return (point, n, to);
    }
    let (blo, bhi) = q.bounds();
    let reach = (bhi - blo).length();
    let axes = [
        glam::Vec3::X,
        glam::Vec3::NEG_X,
        glam::Vec3::Y,
        glam::Vec3::NEG_Y,
        glam::Vec3::Z,
        glam::Vec3::NEG_Z,
    ];
    let best = axes
        .into_iter()
        .filter_map(|axis| {
            let d = q.ray_distance(p, pose.unrotate(axis), reach)?;
            let at = pose.apply(p + pose.unrotate(axis) * d);
            let to = at + axis * off(d);
            in_box(to).then_some((d, at, axis, to))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((_, at, axis, to)) => (at, axis, to),
        None => (point, n, to.clamp(lo, hi)),
    }
}

/// Adds the boundary's pressure and friction accelerations to every fluid particle. `vel`
/// is v^{n−½}, as the fluid's viscosity sees it.
#[allow(clippy::too_many_arguments)]
pub fn boundary_forces(
    c: &Constants,
    grid: &Grid,
    boundary: &Boundary,
    pos: &[Vec3A],
    vel: &[Vec3A],
    density: &[f32],
    pressure: &[f32],
    acc: &mut [Vec3A],
) {
    acc.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, a)| {
            let (xi, vi, rhoi, pi) = (pos[i], vel[i], density[i], pressure[i]);
            let mut sum = Vec3A::ZERO;
            for_each_candidate(grid, &boundary.index, grid.cell_of(xi.into()), |b| {
                let r = xi - boundary.pos[b];
                let r2 = r.length_squared();
                if r2 < c.kernels.h2 {
                    let bp = (boundary.density[b], boundary.pressure[b]);
                    let (p, f) = pair(c, r, r2, vi, rhoi, pi, boundary.psi[b], boundary.vel[b], bp);
                    sum += p + f;
                }
            });
            *a += sum;
        });
}

/// The force of the fluid on each boundary particle: −m Σ_i (its pair accelerations), from
/// the fluid's cell index `index` (the fluid arrays in its order).
#[allow(clippy::too_many_arguments)]
pub fn boundary_reaction(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    boundary: &mut Boundary,
    pos: &[Vec3A],
    vel: &[Vec3A],
    density: &[f32],
    pressure: &[f32],
) {
    let (bpos, bvel, psi) = (&boundary.pos, &boundary.vel, &boundary.psi);
    let (brho, bp) = (&boundary.density, &boundary.pressure);
    boundary
        .pressure_force
        .par_iter_mut()
        .zip(boundary.friction_force.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(b, (fp, ff))| {
            let xb = bpos[b];
            let (mut sp, mut sf) = (Vec3A::ZERO, Vec3A::ZERO);
            for_each_candidate(grid, index, grid.cell_of(xb.into()), |i| {
                let r = pos[i] - xb;
                let r2 = r.length_squared();
                if r2 < c.kernels.h2 {
                    let (p, f) = pair(
                        c,
                        r,
                        r2,
                        vel[i],
                        density[i],
                        pressure[i],
                        psi[b],
                        bvel[b],
                        (brho[b], bp[b]),
                    );
                    sp += p;
                    sf += f;
                }
            });
            *fp = -sp * c.mass;
            *ff = -sf * c.mass;
        });
}
