//! Mesh obstacles in the DFSPH solver: the weakly compressible solver's Akinci et al. (2012)
//! boundary particles ([`super::boundary`]: sampling, Ψ_b, the density share, friction,
//! `keep_out`, moving bodies) coupled to Bender & Koschier's pressure solves as SPlisHSPlasH's
//! `DFSPH` does with `BoundaryModel_Akinci2012`:
//!
//! - the density: ρ_i += Σ_b Ψ_b W_ib ([`super::boundary::boundary_density`], the same code);
//! - the boundary pairs ([`dfsph_boundary_pairs`]): per fluid particle, each boundary particle
//!   closer than h with Ψ_b ∇W_ib and the body's velocity there, found once per step after the
//!   sort and read by the factor (Σ_b Ψ_b ∇W_ib in the sum's square; a boundary particle has
//!   no κ of its own, so it is not among the squares), by both solves' density rates
//!   (Σ_b Ψ_b (v_i − v_b)·∇W_ib) and kicks (v_i −= (1/Δt) Σ_b Ψ_b δ_i ∇W_ib: the boundary
//!   pushes with the fluid particle's own value, SPlisHSPlasH's `1.0 * ki`), and by the
//!   viscosity (the boundary's friction term at the body's velocity);
//! - the force on each body: per boundary particle the reaction of the pushes it gave,
//!   m Σ_i Ψ_b (K_i/Δt²) ∇W_ib with K_i the σ that particle i's solves applied over the step
//!   (warm starts and iterations, each solve over its own Δt²), which is Akinci's pressure
//!   force with the fluid's pressure p_i/ρ_i² = K_i/Δt² ([`dfsph_pressure_reaction`]), and
//!   the reaction of the friction ([`dfsph_friction_reaction`]). Both are gathers over the
//!   fluid's cells from the boundary particle's side, with the weakly compressible solver's
//!   pair functions, so the bodies' forces sum as [`super::Boundary::body_forces`] sums them.

use super::boundary::{friction_pair, pressure_pair, Boundary};
use super::dfsph_pairs::{BoundaryPair, Pairs};
use super::{Constants, MIN_CHUNK};
use crate::grid::{for_each_candidate, CellIndex, Grid};
use glam::Vec3A;
use rayon::prelude::*;

/// Finds every fluid particle's boundary pairs into `pairs` (`pos` in the fluid's storage
/// order; the boundary sorted over the same `grid`).
pub fn dfsph_boundary_pairs(
    c: &Constants,
    grid: &Grid,
    boundary: &Boundary,
    pos: &[Vec3A],
    pairs: &mut Pairs,
) {
    let per: Vec<Vec<BoundaryPair>> = pos
        .par_iter()
        .with_min_len(MIN_CHUNK)
        .map(|&xi| {
            let mut out = Vec::new();
            for_each_candidate(grid, &boundary.index, grid.cell_of(xi.into()), |b| {
                let r = xi - boundary.pos[b];
                let r2 = r.length_squared();
                if r2 < c.kernels.h2 {
                    let len = r2.sqrt();
                    let psi = boundary.psi[b];
                    let grad = if len > 0.0 {
                        -(psi * c.kernels.gradient_factor(len)) * r
                    } else {
                        Vec3A::ZERO
                    };
                    out.push(BoundaryPair {
                        grad,
                        vel: boundary.vel[b],
                        len,
                        psi,
                        b: b as u32,
                    });
                }
            });
            out
        })
        .collect();
    pairs.boundary_start.clear();
    pairs.boundary.clear();
    pairs.boundary_start.push(0);
    for p in &per {
        pairs.boundary.extend_from_slice(p);
        pairs.boundary_start.push(pairs.boundary.len() as u32);
    }
}

/// The pressure force of the fluid on each boundary particle over the step,
/// −m Σ_i (−Ψ_b `coefficient_i` ∇W_ib), into `boundary.pressure_force`: `coefficient` is per
/// fluid slot the σ its solves applied over their Δt² (κ_i/ρ_i), `index` the fluid's cells,
/// `pos` the fluid's positions in that order (the step's pairs' positions).
pub fn dfsph_pressure_reaction(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    boundary: &mut Boundary,
    pos: &[Vec3A],
    coefficient: &[f32],
) {
    let (bpos, psi) = (&boundary.pos, &boundary.psi);
    boundary
        .pressure_force
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(b, fp)| {
            let xb = bpos[b];
            let mut sum = Vec3A::ZERO;
            for_each_candidate(grid, index, grid.cell_of(xb.into()), |i| {
                let r = pos[i] - xb;
                let r2 = r.length_squared();
                if r2 < c.kernels.h2 {
                    sum += pressure_pair(c, r, r2.sqrt(), psi[b], coefficient[i]);
                }
            });
            *fp = -sum * c.mass;
        });
}

/// The friction force of the fluid on each boundary particle, −m Σ_i (its friction
/// acceleration on i), into `boundary.friction_force`, at the velocities `vel` the
/// non-pressure accelerations saw.
pub fn dfsph_friction_reaction(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    boundary: &mut Boundary,
    pos: &[Vec3A],
    vel: &[Vec3A],
    density: &[f32],
) {
    let (bpos, bvel, psi) = (&boundary.pos, &boundary.vel, &boundary.psi);
    boundary
        .friction_force
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(b, ff)| {
            let xb = bpos[b];
            let mut sum = Vec3A::ZERO;
            for_each_candidate(grid, index, grid.cell_of(xb.into()), |i| {
                let r2 = (pos[i] - xb).length_squared();
                if r2 < c.kernels.h2 {
                    sum += friction_pair(c, r2.sqrt(), vel[i], density[i], psi[b], bvel[b]);
                }
            });
            *ff = -sum * c.mass;
        });
}
