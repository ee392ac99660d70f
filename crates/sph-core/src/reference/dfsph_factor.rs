//! Twin of the DFSPH `dfsph_factor` stage: the per-particle factor of the pressure solves,
//! 1 / (|Σ_j m ∇W_ij|² + Σ_j |m ∇W_ij|²) (Bender & Koschier 2017, eq. 9 without its ρ_i,
//! which cancels against the 1/ρ_i of the pressure acceleration), over the real neighbours and,
//! with the wall correction, the mirror ghosts ([`super::walls`]), with the full neighbour
//! count (ghosts included) that the divergence solver's surface test reads.

use super::walls::for_each_mirror;
use super::{Constants, MIN_CHUNK};
use crate::grid::{for_each_candidate, CellIndex, Grid};
use glam::Vec3A;
use rayon::prelude::*;

/// Below this denominator \[kg²/m⁸\] (relative to the interior value m² |∇W|² scale) a particle
/// has no neighbour to push: its factor is 0 and the solves leave it alone.
fn tiny(c: &Constants) -> f32 {
    let g = c.mass * c.kernels.gradient_factor(0.5 * c.kernels.h) * 0.5 * c.kernels.h;
    1e-6 * g * g
}

/// Adds one neighbour at r = x_i − x_j to the gradient sum and the sum of squares.
#[inline]
fn add(c: &Constants, r: Vec3A, r2: f32, grad: &mut Vec3A, squares: &mut f32) {
    let len = r2.sqrt();
    if len > 0.0 {
        // m ∇W_ij = −m g(|r|) r.
        let g = -(c.mass * c.kernels.gradient_factor(len)) * r;
        *grad += g;
        *squares += g.length_squared();
    }
}

/// The factor of every particle and its neighbour count with the ghosts (self excluded).
/// `pos` must be in the order of `index`.
pub fn dfsph_factor(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    pos: &[Vec3A],
    factor: &mut [f32],
    full_neighbours: &mut [u32],
) {
    let tiny = tiny(c);
    factor
        .par_iter_mut()
        .zip(full_neighbours.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, (f, n))| {
            let xi = pos[i];
            let mut grad = Vec3A::ZERO;
            let mut squares = 0.0f32;
            let mut count = 0u32;
            for_each_candidate(grid, index, grid.cell_of(xi.into()), |j| {
                let r = xi - pos[j];
                let r2 = r.length_squared();
                if r2 < c.kernels.h2 && j != i {
                    add(c, r, r2, &mut grad, &mut squares);
                    count += 1;
                }
            });
            if c.wall_correction {
                for_each_mirror(c, xi, |m| {
                    for_each_candidate(grid, index, grid.cell_of(m.position(xi).into()), |j| {
                        let r = xi - m.position(pos[j]);
                        let r2 = r.length_squared();
                        if r2 < c.kernels.h2 {
                            add(c, r, r2, &mut grad, &mut squares);
                            count += 1;
                        }
                    });
                });
            }
            let denominator = grad.length_squared() + squares;
            *f = if denominator > tiny {
                1.0 / denominator
            } else {
                0.0
            };
            *n = count;
        });
}
