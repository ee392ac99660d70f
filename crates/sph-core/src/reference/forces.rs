//! Twin of the GPU `forces` stage (`shaders/forces.wgsl`): the acceleration of every sorted
//! particle, gravity, pressure and viscosity ([`crate::kernels::Kernels`]), with the mirror
//! ghosts of the walls ([`super::walls`]) when the wall correction is on.

use super::walls::for_each_mirror;
use super::{Constants, MIN_CHUNK};
use crate::grid::{for_each_candidate, CellIndex, Grid};
use glam::Vec3A;
use rayon::prelude::*;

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
    let k = &c.kernels;
    let len = r2.sqrt();
    if len > 0.0 {
        *f_p += r * (k.pressure_factor(pi, rhoi, pj, rhoj) * k.gradient_factor(len));
    }
    *f_v += (vj - vi) * k.viscosity_factor(len, rhoi, rhoj);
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
                if r2 < c.kernels.h2 && j != i {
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
                        if r2 < c.kernels.h2 {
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
