//! The walls of the box as mirrors (the boundary density correction), shared by the
//! [`super::density()`] and [`super::forces()`] twins.
//!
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

use super::Constants;
use glam::Vec3A;

/// A mirror of the box: R(x) = sign ⊙ x + offset (a reflection across one, two or three walls).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// +1 or −1 per axis (−1 on the mirrored axes).
    pub sign: Vec3A,
    /// The translation after the sign \[m\].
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
        if x[axis] - lo < c.kernels.h {
            opts[axis][count[axis]] = (-1.0, 2.0 * lo);
            count[axis] += 1;
        }
        if hi - x[axis] < c.kernels.h {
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
