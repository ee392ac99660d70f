//! Twin of the GPU `density` stage (`shaders/density.wgsl`): density, pressure and neighbour
//! count of every sorted particle over the 27 cells around it, with the mirror ghosts of the
//! walls ([`super::walls`]) when the wall correction is on.

use super::walls::for_each_mirror;
use super::{Constants, MIN_CHUNK};
use crate::grid::{for_each_candidate, CellIndex, Grid};
use glam::Vec3A;
use rayon::prelude::*;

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
                if r2 < c.kernels.h2 {
                    sum += c.kernels.density(r2);
                    count += 1;
                }
            });
            if c.wall_correction {
                for_each_mirror(c, xi, |m| {
                    let y = m.position(xi);
                    for_each_candidate(grid, index, grid.cell_of(y.into()), |k| {
                        let r2 = (y - pos[k]).length_squared();
                        if r2 < c.kernels.h2 {
                            sum += c.kernels.density(r2);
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
