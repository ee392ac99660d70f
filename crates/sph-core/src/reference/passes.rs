//! The passes of one step, as free functions over particle slices in sorted order.
//!
//! ## Walls: mirror particles (the boundary density correction)
//! Each wall of the box is a mirror. A particle within h of a wall sees, besides the fluid, the
//! fluid's mirror image beyond that wall (and, near an edge or a corner, the images across two
//! or three walls): ghosts at R(x_j) with the density and pressure of j and the mirrored
//! velocity. So a wall particle has a full neighbourhood: the first lattice layer starts at
//! exactly ρ0 instead of about 0.55 ρ0, its pressure does not clamp to 0, and the fluid behind
//! does not press it onto the wall. Because |x_i − R x_j| = |R x_i − x_j|, the ghosts near x_i
//! are found as the real particles near R(x_i), with the same 27-cell search. In the consistent
//! formulation the ghost terms are part of the same energy, so energy stays conserved. The
//! ghosts' velocity sets the wall's friction through the viscosity term: reversed for a
//! no-slip wall (the default, as real walls are; without it a dam-break front runs 8–10%
//! ahead of Martin & Moyce's), normal part reversed for a free-slip wall.

use crate::grid::{for_each_candidate, CellIndex, Grid};
use crate::params::{Formulation, SimParams};
use glam::Vec3A;
use rayon::prelude::*;
use std::f32::consts::PI;

/// Particles below this many per rayon task are not split further.
const MIN_CHUNK: usize = 256;

/// Constants of the force and density sums, computed once per run from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constants {
    pub formulation: Formulation,
    pub h: f32,
    pub h2: f32,
    pub mass: f32,
    pub rest_density: f32,
    pub stiffness: f32,
    pub clamp_pressure: bool,
    pub wall_correction: bool,
    pub no_slip: bool,
    pub gravity: Vec3A,
    pub box_min: Vec3A,
    pub box_max: Vec3A,
    pub restitution: f32,
    /// poly6: 315/(64 π h⁹); Wendland: 21/(2π h³).
    pub density_coef: f32,
    /// spiky: 45/(π h⁶); Wendland: 210/(π h⁵)/κ (κ the gradient correction).
    pub gradient_coef: f32,
    /// m μ 45/(π h⁶).
    pub viscosity_coef: f32,
}

impl Constants {
    /// The constants for `params` with particle mass `mass`.
    pub fn new(params: &SimParams, mass: f32) -> Self {
        let h = params.h;
        let (density_coef, gradient_coef) = match params.formulation {
            Formulation::Classic => (315.0 / (64.0 * PI * h.powi(9)), 45.0 / (PI * h.powi(6))),
            Formulation::Consistent => (
                21.0 / (2.0 * PI * h * h * h),
                210.0 / (PI * h.powi(5)) / params.gradient_correction(),
            ),
        };
        Self {
            formulation: params.formulation,
            h,
            h2: h * h,
            mass,
            rest_density: params.rest_density,
            stiffness: params.stiffness,
            clamp_pressure: params.clamp_pressure,
            wall_correction: params.wall_correction,
            no_slip: params.no_slip,
            gravity: params.gravity.into(),
            box_min: params.box_min.into(),
            box_max: params.box_max.into(),
            restitution: params.restitution,
            density_coef,
            gradient_coef,
            viscosity_coef: mass * params.viscosity * 45.0 / (PI * h.powi(6)),
        }
    }

    /// Kernel value W(r) of the density kernel, from r².
    #[inline]
    pub fn density_kernel(&self, r2: f32) -> f32 {
        match self.formulation {
            Formulation::Classic => {
                let d = self.h2 - r2;
                self.density_coef * d * d * d
            }
            Formulation::Consistent => {
                let q = r2.sqrt() / self.h;
                let a = 1.0 - q;
                let a2 = a * a;
                self.density_coef * a2 * a2 * (1.0 + 4.0 * q)
            }
        }
    }

    /// Equation of state.
    #[inline]
    pub fn pressure(&self, density: f32) -> f32 {
        let p = self.stiffness * (density - self.rest_density);
        if self.clamp_pressure {
            p.max(0.0)
        } else {
            p
        }
    }
}

/// Cell hash of every particle.
pub fn hash(grid: &Grid, pos: &[Vec3A], hashes: &mut Vec<u32>) {
    hashes.clear();
    hashes.par_extend(
        pos.par_iter()
            .with_min_len(MIN_CHUNK)
            .map(|&p| grid.hash_of(p.into())),
    );
}

/// Gathers `src` into sorted order: `dst[k] = src[order[k]]`.
pub fn reorder<T: Copy + Send + Sync>(order: &[u32], src: &[T], dst: &mut Vec<T>) {
    dst.clear();
    dst.par_extend(
        order
            .par_iter()
            .with_min_len(MIN_CHUNK)
            .map(|&i| src[i as usize]),
    );
}

/// A mirror of the box: R(x) = sign ⊙ x + offset (a reflection across one, two or three walls).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    pub sign: Vec3A,
    pub offset: Vec3A,
}

impl Mirror {
    /// The image of a position.
    #[inline]
    pub fn position(&self, x: Vec3A) -> Vec3A {
        self.sign * x + self.offset
    }
    /// The image of a velocity: reversed (no-slip: the fluid at the wall is at rest) or with
    /// only its normal components reversed (free-slip).
    #[inline]
    pub fn velocity(&self, v: Vec3A, no_slip: bool) -> Vec3A {
        if no_slip {
            -v
        } else {
            self.sign * v
        }
    }
}

/// Calls `f` with every mirror whose ghosts can lie within h of `x`: the reflections across
/// each wall nearer than h, and their combinations across two and three axes.
#[inline]
pub fn for_each_mirror(c: &Constants, x: Vec3A, mut f: impl FnMut(Mirror)) {
    // Per axis: (sign, offset) options; index 0 is the identity.
    let mut opts = [[(1.0f32, 0.0f32); 3]; 3];
    let mut count = [1usize; 3];
    for axis in 0..3 {
        let (lo, hi) = (c.box_min[axis], c.box_max[axis]);
        if x[axis] - lo < c.h {
            opts[axis][count[axis]] = (-1.0, 2.0 * lo);
            count[axis] += 1;
        }
        if hi - x[axis] < c.h {
            opts[axis][count[axis]] = (-1.0, 2.0 * hi);
            count[axis] += 1;
        }
    }
    for a in 0..count[0] {
        for b in 0..count[1] {
            for d in 0..count[2] {
                if a == 0 && b == 0 && d == 0 {
                    continue;
                }
                let (ox, oy, oz) = (opts[0][a], opts[1][b], opts[2][d]);
                f(Mirror {
                    sign: Vec3A::new(ox.0, oy.0, oz.0),
                    offset: Vec3A::new(ox.1, oy.1, oz.1),
                });
            }
        }
    }
}

/// Density (mirror ghosts included when `wall_correction`), pressure and neighbour count
/// (real particles only) of every particle. `pos` must be in the order of `index`.
pub fn density(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    pos: &[Vec3A],
    density: &mut [f32],
    pressure: &mut [f32],
    neighbours: &mut [u32],
) {
    density
        .par_iter_mut()
        .zip(pressure.par_iter_mut())
        .zip(neighbours.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, ((rho, p), n))| {
            let xi = pos[i];
            let mut sum = 0.0f32;
            let mut count = 0u32;
            for_each_candidate(grid, index, grid.cell_of(xi.into()), |k| {
                let r2 = (xi - pos[k]).length_squared();
                if r2 < c.h2 {
                    sum += c.density_kernel(r2);
                    count += 1;
                }
            });
            if c.wall_correction {
                for_each_mirror(c, xi, |m| {
                    let y = m.position(xi);
                    for_each_candidate(grid, index, grid.cell_of(y.into()), |k| {
                        let r2 = (y - pos[k]).length_squared();
                        if r2 < c.h2 {
                            sum += c.density_kernel(r2);
                        }
                    });
                });
            }
            let r = c.mass * sum;
            *rho = r;
            *p = c.pressure(r);
            *n = count - 1;
        });
}

/// Pressure and viscosity terms of particle i with a neighbour at r = x_i − x_j of velocity
/// `vj`, density `rhoj` and pressure `pj`, added to `f_p` (times m) and `f_v` (times m μ 45/(π h⁶)).
#[inline]
#[allow(clippy::too_many_arguments)]
fn pair(
    c: &Constants,
    r: Vec3A,
    r2: f32,
    vi: Vec3A,
    rhoi: f32,
    pi: f32,
    vj: Vec3A,
    rhoj: f32,
    pj: f32,
    f_p: &mut Vec3A,
    f_v: &mut Vec3A,
) {
    let len = r2.sqrt();
    if len > 0.0 {
        match c.formulation {
            Formulation::Consistent => {
                let q = len / c.h;
                let w = 1.0 - q;
                let sym = pi / (rhoi * rhoi) + pj / (rhoj * rhoj);
                *f_p += r * (sym * (c.gradient_coef * w * w * w));
            }
            Formulation::Classic => {
                let d = c.h - len;
                let sym = (pi + pj) / (2.0 * rhoi * rhoj);
                *f_p += r * (sym * (c.gradient_coef * d * d / len));
            }
        }
    }
    *f_v += (vj - vi) * ((c.h - len) / (rhoi * rhoj));
}

/// Acceleration of every particle: gravity, pressure, viscosity, with the mirror ghosts when
/// `wall_correction`. `vel` is v^{n−½}, the velocity the viscosity term sees.
#[allow(clippy::too_many_arguments)]
pub fn forces(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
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
            let mut f_p = Vec3A::ZERO;
            let mut f_v = Vec3A::ZERO;
            for_each_candidate(grid, index, grid.cell_of(xi.into()), |j| {
                let r = xi - pos[j];
                let r2 = r.length_squared();
                if r2 < c.h2 && j != i {
                    pair(
                        c,
                        r,
                        r2,
                        vi,
                        rhoi,
                        pi,
                        vel[j],
                        density[j],
                        pressure[j],
                        &mut f_p,
                        &mut f_v,
                    );
                }
            });
            if c.wall_correction {
                for_each_mirror(c, xi, |m| {
                    for_each_candidate(grid, index, grid.cell_of(m.position(xi).into()), |j| {
                        let r = xi - m.position(pos[j]);
                        let r2 = r.length_squared();
                        if r2 < c.h2 {
                            pair(
                                c,
                                r,
                                r2,
                                vi,
                                rhoi,
                                pi,
                                m.velocity(vel[j], c.no_slip),
                                density[j],
                                pressure[j],
                                &mut f_p,
                                &mut f_v,
                            );
                        }
                    });
                });
            }
            *a = c.gravity + f_p * c.mass + f_v * c.viscosity_coef;
        });
}

/// Leapfrog kick and drift with the walls: v += a Δt, x += v Δt; a particle past a wall is
/// reflected back inside (its overshoot scaled by e) and its normal velocity reversed and
/// scaled by e. Positions always end inside the box.
pub fn integrate(c: &Constants, dt: f32, pos: &mut [Vec3A], vel: &mut [Vec3A], acc: &[Vec3A]) {
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(acc.par_iter())
        .with_min_len(MIN_CHUNK)
        .for_each(|((x, v), a)| {
            let (nx, nv) = integrate_one(c, dt, *x, *v, *a);
            *x = nx;
            *v = nv;
        });
}

/// [`integrate`] for one particle.
#[inline]
pub fn integrate_one(c: &Constants, dt: f32, x: Vec3A, v: Vec3A, a: Vec3A) -> (Vec3A, Vec3A) {
    let mut v = v + a * dt;
    let mut x = x + v * dt;
    let e = c.restitution;
    for axis in 0..3 {
        let (lo, hi) = (c.box_min[axis], c.box_max[axis]);
        if x[axis] < lo {
            x[axis] = lo + e * (lo - x[axis]);
            if v[axis] < 0.0 {
                v[axis] *= -e;
            }
        } else if x[axis] > hi {
            x[axis] = hi - e * (x[axis] - hi);
            if v[axis] > 0.0 {
                v[axis] *= -e;
            }
        }
        // A NaN stays NaN (the guards report it); anything else ends inside the box.
        x[axis] = x[axis].clamp(lo, hi);
    }
    (x, v)
}
