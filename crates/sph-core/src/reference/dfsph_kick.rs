//! Twin of the DFSPH `dfsph_kick` stage: the velocity update of one pressure iteration,
//! Δv_i = −(1/Δt) Σ_j m (σ_i + σ_j) ∇W_ij over the real neighbours and the mirror ghosts (a
//! ghost carries the σ of the particle it mirrors). A gather: each particle sums its own
//! update, so the pass is deterministic and needs no atomics.

use super::walls::for_each_mirror;
use super::{Constants, MIN_CHUNK};
use crate::grid::{for_each_candidate, CellIndex, Grid};
use glam::Vec3A;
use rayon::prelude::*;

/// Applies the σ of one iteration (or of a warm start) to `vel`; `vel_in` is read, `vel`
/// written (they may not alias: the update of i reads only σ and positions, so the two arrays
/// differ only by the update itself and `vel_in` is the velocity before it).
#[allow(clippy::too_many_arguments)]
pub fn dfsph_kick(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    dt: f32,
    pos: &[Vec3A],
    sigma: &[f32],
    vel_in: &[Vec3A],
    vel: &mut [Vec3A],
) {
    let scale = c.mass / dt;
    vel.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, v)| {
            let (xi, si) = (pos[i], sigma[i]);
            let mut sum = Vec3A::ZERO;
            let mut pair = |r: Vec3A, sj: f32| {
                let r2 = r.length_squared();
                if r2 < c.kernels.h2 && r2 > 0.0 {
                    // −(σ_i + σ_j) ∇W_ij = (σ_i + σ_j) g r.
                    sum += r * ((si + sj) * c.kernels.gradient_factor(r2.sqrt()));
                }
            };
            for_each_candidate(grid, index, grid.cell_of(xi.into()), |j| {
                if j != i {
                    pair(xi - pos[j], sigma[j]);
                }
            });
            if c.wall_correction {
                for_each_mirror(c, xi, |m| {
                    for_each_candidate(grid, index, grid.cell_of(m.position(xi).into()), |j| {
                        pair(xi - m.position(pos[j]), sigma[j]);
                    });
                });
            }
            *v = vel_in[i] + sum * scale;
        });
}
