//! Twin of the DFSPH `dfsph_factor` stage: the per-particle factor of the pressure solves,
//! 1 / (|Σ_j m ∇W_ij|² + Σ_j |m ∇W_ij|²) (Bender & Koschier 2017, eq. 9 without its ρ_i,
//! which cancels against the 1/ρ_i of the pressure acceleration), over the step's pairs
//! ([`super::dfsph_pairs()`]: the real neighbours and, with the wall correction, the mirror
//! ghosts), with the full neighbour count (ghosts included) that the divergence solver's
//! surface test reads. With mesh obstacles the boundary particles' Ψ_b ∇W_ib join the sum
//! (Bender & Koschier 2017 with Akinci et al. 2012's boundary, as SPlisHSPlasH's
//! `computeDFSPHFactor`): |Σ_j m ∇W_ij + Σ_b Ψ_b ∇W_ib|² + Σ_j |m ∇W_ij|².

use super::dfsph_pairs::Pairs;
use super::{Constants, MIN_CHUNK};
use glam::Vec3A;
use rayon::prelude::*;

/// Below this denominator \[kg²/m⁸\] (relative to the interior value m² |∇W|² scale) a particle
/// has no neighbour to push: its factor is 0 and the solves leave it alone.
pub fn tiny(c: &Constants) -> f32 {
    let g = c.mass * c.kernels.gradient_factor(0.5 * c.kernels.h) * 0.5 * c.kernels.h;
    1e-6 * g * g
}

/// The factor of every particle and its neighbour count with the ghosts (self excluded),
/// from the step's [`Pairs`].
pub fn dfsph_factor(c: &Constants, pairs: &Pairs, factor: &mut [f32], full_neighbours: &mut [u32]) {
    let tiny = tiny(c);
    factor
        .par_iter_mut()
        .zip(full_neighbours.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, (f, n))| {
            let mut grad = Vec3A::ZERO;
            let mut squares = 0.0f32;
            let own = pairs.of(i);
            for p in own {
                grad += p.grad;
                squares += p.grad.length_squared();
            }
            // Boundary particles push with the particle's own value (no κ of their own): in
            // the sum's square, not among the squares.
            let boundary = pairs.boundary_of(i);
            for b in boundary {
                grad += b.grad;
            }
            let denominator = grad.length_squared() + squares;
            *f = if denominator > tiny {
                1.0 / denominator
            } else {
                0.0
            };
            // A boundary particle stands for a lattice row of fluid, as a ghost does: a
            // particle on a body's face is not at the free surface.
            *n = (own.len() + boundary.len()) as u32;
        });
}
