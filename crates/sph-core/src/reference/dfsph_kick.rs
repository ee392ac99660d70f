//! Twin of the DFSPH `dfsph_kick` stage: the velocity update of one pressure iteration,
//! Δv_i = −(1/Δt) Σ_j m (δ_i + δ_j) ∇W_ij over the step's pairs ([`super::dfsph_pairs()`]:
//! the real neighbours and the mirror ghosts; a ghost carries the δ of the particle it
//! mirrors), and with mesh obstacles −(1/Δt) Σ_b Ψ_b δ_i ∇W_ib (the boundary acts with the
//! fluid particle's own δ_i). A gather: each particle sums its own
//! update, so the pass is deterministic and needs no atomics.

use super::dfsph_pairs::Pairs;
use super::MIN_CHUNK;
use glam::Vec3A;
use rayon::prelude::*;

/// Applies the δ of one iteration (or of a warm start) to `vel`; `vel_in` is read, `vel`
/// written (they may not alias).
pub fn dfsph_kick(pairs: &Pairs, dt: f32, delta: &[f32], vel_in: &[Vec3A], vel: &mut [Vec3A]) {
    let scale = -1.0 / dt;
    vel.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, v)| {
            let di = delta[i];
            let mut sum: Vec3A = pairs
                .of(i)
                .iter()
                .map(|p| p.grad * (di + delta[p.j as usize]))
                .sum();
            // A boundary particle pushes with the particle's own δ_i (the boundary has no
            // pressure value of its own: SPlisHSPlasH's Akinci branch).
            for b in pairs.boundary_of(i) {
                sum += b.grad * di;
            }
            *v = vel_in[i] + sum * scale;
        });
}
