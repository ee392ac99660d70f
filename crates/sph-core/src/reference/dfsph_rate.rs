//! Twin of the DFSPH `dfsph_rate` stage: the density rate Dρ_i/Dt = Σ_j m (v_i − v_j)·∇W_ij
//! at the current velocities over the step's pairs ([`super::dfsph_pairs()`]: mirror ghosts
//! included, with the free-slip image of the velocity: a wall stops the flow through it,
//! whatever its friction; and with mesh obstacles Σ_b Ψ_b (v_i − v_b)·∇W_ib over the boundary
//! particles at the body's velocity, as SPlisHSPlasH's `computeDensityChange` and
//! `computeDensityAdv` with Akinci boundaries), turned into each
//! particle's error e_i ≥ 0, its pressure value δ_i for this iteration, and its share of the
//! mean error.
//!
//! * Divergence solve: e_i = max(Dρ_i/Dt, 0), and 0 for a particle with fewer than the surface
//!   threshold of neighbours (ghosts included: a free-surface particle that moves out is not
//!   held back); δ_i = Δt e_i factor_i; error share Δt e_i / ρ0.
//! * Density solve: e_i = max(ρ_i + Δt Dρ_i/Dt − ρ0, 0), the predicted compression;
//!   δ_i = e_i factor_i; error share e_i / ρ0.
//!
//! The kick of [`super::dfsph_kick()`] applies δ: Δv_i = −(1/Δt) Σ_j m (δ_i + δ_j) ∇W_ij,
//! which removes e_i to first order (Bender & Koschier 2017, eqs. 9 and 12). Only
//! compressions are corrected (no tension at the free surface), as in SPlisHSPlasH.

use super::dfsph_pairs::Pairs;
use super::{Constants, MIN_CHUNK};
use glam::Vec3A;
use rayon::prelude::*;

/// Which of the two solves an iteration belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solve {
    /// The divergence solver (Dρ/Dt → 0).
    Divergence,
    /// The constant-density solver (ρ* → ρ0).
    Density,
}

/// The density rate of particle `i` \[kg/(m³ s)\].
#[inline]
pub fn density_rate(pairs: &Pairs, vel: &[Vec3A], i: usize) -> f32 {
    let vi = vel[i];
    let mut rate: f32 = pairs
        .of(i)
        .iter()
        .map(|p| (vi - p.image(vel[p.j as usize])).dot(p.grad))
        .sum();
    // The obstacles: Σ_b Ψ_b (v_i − v_b)·∇W_ib, v_b the body's velocity there.
    for b in pairs.boundary_of(i) {
        rate += (vi - b.vel).dot(b.grad);
    }
    rate
}

/// One iteration's pressure value δ and error share of every particle (written to `delta`
/// and `share`; the mean error is the mean of `share`, summed in a fixed order by the caller
/// so that the solver stays deterministic). `density` and `factor` are the step's,
/// `full_neighbours` from [`super::dfsph_factor()`], `min_neighbours` the divergence solve's
/// surface threshold.
#[allow(clippy::too_many_arguments)]
pub fn dfsph_rate(
    c: &Constants,
    pairs: &Pairs,
    solve: Solve,
    dt: f32,
    min_neighbours: u32,
    vel: &[Vec3A],
    density: &[f32],
    factor: &[f32],
    full_neighbours: &[u32],
    delta: &mut [f32],
    share: &mut [f32],
) {
    delta
        .par_iter_mut()
        .zip(share.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, (s, out))| {
            let rate = density_rate(pairs, vel, i);
            let (value, error) = match solve {
                Solve::Divergence if full_neighbours[i] < min_neighbours => (0.0, 0.0),
                Solve::Divergence => {
                    let e = rate.max(0.0);
                    (dt * e * factor[i], dt * e / c.rest_density)
                }
                Solve::Density => {
                    let e = (density[i] + dt * rate - c.rest_density).max(0.0);
                    (e * factor[i], e / c.rest_density)
                }
            };
            *s = value;
            *out = error;
        });
}
