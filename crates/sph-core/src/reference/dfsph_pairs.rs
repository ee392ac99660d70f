//! The neighbour pairs of a DFSPH step, found once after the sort (with the densities, in
//! the same search) and read by every iteration of both pressure solves
//! ([`super::dfsph_rate()`], [`super::dfsph_kick()`]), by [`super::dfsph_factor()`] and by
//! the non-pressure accelerations ([`dfsph_forces`]): for each particle, its real neighbours closer than h and the
//! mirror ghosts of the walls ([`super::walls`]) that are, each with the pair's m ∇W_ij. An
//! iteration is then a sweep over stored pairs instead of a 27-cell search with a kernel
//! evaluation per pair, which is what made the solves cost 10× a weakly compressible step.
//! Pairs are stored in the order of that search, so every sum keeps its order.

use super::boundary::friction_pair;
use super::walls::for_each_mirror;
use super::{Constants, MIN_CHUNK};
use crate::grid::{for_each_candidate, CellIndex, Grid};
use glam::Vec3A;
use rayon::prelude::*;

/// One neighbour of a particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    /// m ∇W_ij \[kg/m⁴\] (∇ with respect to x_i; x_j the ghost's position for a ghost).
    pub grad: Vec3A,
    /// |x_i − x_j| \[m\] (the viscosity term's).
    pub len: f32,
    /// The neighbour's storage slot (the mirrored particle's, for a ghost).
    pub j: u32,
    /// 0 for a real neighbour; for a ghost, bit a set when axis a is mirrored.
    pub mirror: u32,
}

impl Pair {
    /// The velocity the pair sees of particle j in the pressure solves: its own, or for a
    /// ghost the free-slip image (the mirrored components reversed).
    #[inline]
    pub fn image(&self, v: Vec3A) -> Vec3A {
        if self.mirror == 0 {
            v
        } else {
            let flip = |a: u32| {
                if self.mirror & (1 << a) != 0 {
                    -1.0
                } else {
                    1.0
                }
            };
            v * Vec3A::new(flip(0), flip(1), flip(2))
        }
    }

    /// The velocity the viscosity term sees of particle j: its own, or for a ghost the
    /// wall's image (reversed for no-slip walls, as [`super::walls::Mirror::velocity`]).
    #[inline]
    pub fn friction_image(&self, v: Vec3A, no_slip: bool) -> Vec3A {
        match (self.mirror, no_slip) {
            (0, _) => v,
            (_, true) => -v,
            (_, false) => self.image(v),
        }
    }
}

/// One boundary particle (of a mesh obstacle, [`super::boundary`]) closer than h to a fluid
/// particle: what the pressure solves and the viscosity read of it, fixed for the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryPair {
    /// Ψ_b ∇W_ib \[kg/m⁴\] (∇ with respect to x_i; zero where x_i = x_b).
    pub grad: Vec3A,
    /// The body's velocity at the boundary particle \[m/s\].
    pub vel: Vec3A,
    /// |x_i − x_b| \[m\].
    pub len: f32,
    /// Ψ_b \[kg\].
    pub psi: f32,
    /// The boundary particle's storage slot.
    pub b: u32,
}

/// Every particle's pairs: those of particle i are `pairs[start[i]..start[i + 1]]`, and its
/// boundary pairs `boundary[boundary_start[i]..boundary_start[i + 1]]` (both boundary arrays
/// empty in a scene without obstacles: no boundary term runs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pairs {
    /// First pair of each particle, and the total at the end.
    pub start: Vec<u32>,
    /// The pairs, particle by particle.
    pub pairs: Vec<Pair>,
    /// First boundary pair of each particle, and the total at the end (empty: no obstacles).
    pub boundary_start: Vec<u32>,
    /// The boundary pairs, particle by particle, in the order of the boundary's cell search.
    pub boundary: Vec<BoundaryPair>,
}

impl Pairs {
    /// The pairs of particle `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[Pair] {
        &self.pairs[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// The boundary pairs of particle `i` (none in a scene without obstacles).
    #[inline]
    pub fn boundary_of(&self, i: usize) -> &[BoundaryPair] {
        if self.boundary_start.is_empty() {
            return &[];
        }
        &self.boundary[self.boundary_start[i] as usize..self.boundary_start[i + 1] as usize]
    }
}

/// The pairs of one particle, in search order, with its density (self, neighbours and
/// ghosts, as the `density` stage sums it) and its real neighbour count (self excluded).
fn pairs_of(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    pos: &[Vec3A],
    i: usize,
) -> (Vec<Pair>, f32, u32) {
    let xi = pos[i];
    let mut out = Vec::with_capacity(48);
    let mut sum = 0.0f32;
    let mut count = 0u32;
    let mut add = |r: Vec3A, j: usize, mirror: u32| {
        let r2 = r.length_squared();
        if r2 < c.kernels.h2 {
            sum += c.kernels.density(r2);
            count += u32::from(mirror == 0);
            if r2 > 0.0 {
                // m ∇W_ij = −m g(|r|) r.
                let len = r2.sqrt();
                let grad = -(c.mass * c.kernels.gradient_factor(len)) * r;
                out.push(Pair {
                    grad,
                    len,
                    j: j as u32,
                    mirror,
                });
            }
        }
    };
    for_each_candidate(grid, index, grid.cell_of(xi.into()), |j| {
        add(xi - pos[j], j, 0);
    });
    if c.wall_correction {
        for_each_mirror(c, xi, |m| {
            let mirror = (0..3).fold(0, |b, a| b | (u32::from(m.sign[a] < 0.0) << a));
            for_each_candidate(grid, index, grid.cell_of(m.position(xi).into()), |j| {
                add(xi - m.position(pos[j]), j, mirror);
            });
        });
    }
    // The real loop met i itself (r = 0): in the density, not among the neighbours.
    (out, c.mass * sum, count - 1)
}

/// Finds every particle's pairs into `pairs`, with its density (mirror ghosts included when
/// `wall_correction`) and real neighbour count, in the one search of the step. `pos` must be
/// in the order of `index`.
pub fn dfsph_pairs(
    c: &Constants,
    grid: &Grid,
    index: &CellIndex,
    pos: &[Vec3A],
    pairs: &mut Pairs,
    density: &mut [f32],
    neighbours: &mut [u32],
) {
    let per: Vec<(Vec<Pair>, f32, u32)> = (0..pos.len())
        .into_par_iter()
        .with_min_len(MIN_CHUNK)
        .map(|i| pairs_of(c, grid, index, pos, i))
        .collect();
    pairs.start.clear();
    pairs.pairs.clear();
    pairs.start.push(0);
    for ((p, rho, n), (d, k)) in per
        .iter()
        .zip(density.iter_mut().zip(neighbours.iter_mut()))
    {
        pairs.pairs.extend_from_slice(p);
        pairs.start.push(pairs.pairs.len() as u32);
        *d = *rho;
        *k = *n;
    }
}

/// The non-pressure acceleration of every particle from the step's pairs: gravity and the
/// viscosity term of the weakly compressible solver (`forces` with no pressure), the ghosts
/// with the wall's friction image, and the obstacles' friction (the weakly compressible
/// boundary's own term, [`super::boundary`], at the body's velocity).
pub fn dfsph_forces(
    c: &Constants,
    pairs: &Pairs,
    vel: &[Vec3A],
    density: &[f32],
    acc: &mut [Vec3A],
) {
    acc.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_CHUNK)
        .for_each(|(i, a)| {
            let (vi, rhoi) = (vel[i], density[i]);
            let mut f_v = Vec3A::ZERO;
            for p in pairs.of(i) {
                let j = p.j as usize;
                let vj = p.friction_image(vel[j], c.no_slip);
                f_v += (vj - vi) * c.kernels.viscosity_factor(p.len, rhoi, density[j]);
            }
            *a = c.gravity + f_v * c.viscosity_coef;
            for b in pairs.boundary_of(i) {
                *a += friction_pair(c, b.len, vi, rhoi, b.psi, b.vel);
            }
        });
}
