//! Active bricks: the CPU twin of the GPU mesher's brick stage (sph-wgpu `surface::bricks`,
//! `shaders/surface_bricks.wgsl`).
//!
//! The sampling grid's cells are cut into bricks of [`BRICK`]³; brick b owns the points whose
//! index divided by [`BRICK`] is b (the lowest corner of each of its cells). A brick is
//! active when a cell of it has a corner within R of a particle, so every point with a
//! non-zero field, every crossed edge and every crossed cell lies in an active brick. The
//! active bricks are listed in index order, each given a slot (its place in the list); their
//! points are stored densely, slot by slot, x fastest within a brick. The later stages
//! ([`super::field::brick_field`], [`super::cells::classify`]) work on these slots only.

use super::field::{points_within, SampleGrid};
use glam::{UVec3, Vec3};

/// Cells along each edge of a brick.
pub const BRICK: u32 = 8;
/// Grid points a brick owns (one per cell).
pub const BRICK_POINTS: u32 = BRICK * BRICK * BRICK;
/// The slot of a brick that is not active (WGSL `NONE`).
pub const NO_SLOT: u32 = u32::MAX;

/// The bricks per axis of a grid: ceil((dims − 1) / BRICK), the cells cut into bricks.
pub fn brick_dims(grid: &SampleGrid) -> UVec3 {
    (grid.dims - UVec3::ONE).map(|c| c.div_ceil(BRICK))
}

/// The active bricks of a grid, as the GPU stage leaves them in its buffers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ActiveBricks {
    /// The grid's bricks per axis ([`brick_dims`]).
    pub bricks: UVec3,
    /// The brick index of each slot, ascending.
    pub active: Vec<u32>,
    /// The slot of each brick, [`NO_SLOT`] when it is not active.
    pub brick_map: Vec<u32>,
}

impl ActiveBricks {
    /// The bricks of `grid` that `positions` reach within `radius` \[m\] (the GPU's `mark`
    /// and `compact`, same ranges).
    pub fn of(positions: &[Vec3], grid: &SampleGrid, radius: f32) -> Self {
        let bricks = brick_dims(grid);
        let count = bricks.x as usize * bricks.y as usize * bricks.z as usize;
        let mut flags = vec![false; count];
        let inv_cell = 1.0 / grid.cell;
        'particles: for p in positions {
            let (mut lo, mut hi) = (UVec3::ZERO, UVec3::ZERO);
            for a in 0..3 {
                let Some((r0, r1)) =
                    points_within(p[a], radius, grid.origin[a], grid.dims[a], inv_cell)
                else {
                    continue 'particles;
                };
                // The cells [r0 − 1, r1] have a corner among the points [r0, r1].
                lo[a] = (r0.max(1) - 1) / BRICK;
                hi[a] = r1.min(grid.dims[a] - 2) / BRICK;
            }
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    for x in lo.x..=hi.x {
                        flags[(x + bricks.x * (y + bricks.y * z)) as usize] = true;
                    }
                }
            }
        }
        let mut active = Vec::new();
        let brick_map = flags
            .iter()
            .enumerate()
            .map(|(b, &f)| {
                if f {
                    active.push(b as u32);
                    active.len() as u32 - 1
                } else {
                    NO_SLOT
                }
            })
            .collect();
        Self {
            bricks,
            active,
            brick_map,
        }
    }

    /// Points of the active bricks: slots times [`BRICK_POINTS`].
    pub fn points(&self) -> usize {
        self.active.len() * BRICK_POINTS as usize
    }

    /// The grid point of point `i` of the active bricks (slot `i / BRICK_POINTS`, x fastest
    /// within it); `None` where it lies past the grid (bricks at the far faces are partly
    /// outside).
    pub fn point(&self, i: usize, grid: &SampleGrid) -> Option<UVec3> {
        let b = self.active[i / BRICK_POINTS as usize];
        let l = i as u32 % BRICK_POINTS;
        let (bx, by) = (self.bricks.x, self.bricks.y);
        let brick = UVec3::new(b % bx, (b / bx) % by, b / (bx * by));
        let local = UVec3::new(l % BRICK, (l / BRICK) % BRICK, l / (BRICK * BRICK));
        let g = brick * BRICK + local;
        g.cmplt(grid.dims).all().then_some(g)
    }

    /// The index among the active bricks' points of grid point `g`, `None` when its brick
    /// is not active.
    pub fn index_of(&self, g: UVec3) -> Option<usize> {
        let b = g / BRICK;
        if b.cmpge(self.bricks).any() {
            return None;
        }
        let slot = self.brick_map[(b.x + self.bricks.x * (b.y + self.bricks.y * b.z)) as usize];
        let l = g % BRICK;
        (slot != NO_SLOT)
            .then(|| (slot * BRICK_POINTS + l.x + BRICK * (l.y + BRICK * l.z)) as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point within R of a particle lies in an active brick, with the cells around it;
    /// the list is ascending and the map its inverse.
    #[test]
    fn active_bricks_hold_every_point_a_particle_reaches() {
        let pos = [
            Vec3::new(0.013, -0.2, 1.0),
            Vec3::new(0.31, -0.05, 1.17),
            Vec3::new(0.2, 0.1, 1.02),
        ];
        let (radius, cell) = (0.05, 0.01);
        let grid = SampleGrid::around(&pos, radius, cell).unwrap();
        let a = ActiveBricks::of(&pos, &grid, radius);
        assert!(a.active.windows(2).all(|w| w[0] < w[1]));
        for (slot, &b) in a.active.iter().enumerate() {
            assert_eq!(a.brick_map[b as usize], slot as u32);
        }
        let inactive = a.brick_map.iter().filter(|&&s| s == NO_SLOT).count();
        assert_eq!(inactive + a.active.len(), a.brick_map.len());
        assert!(
            inactive > a.active.len(),
            "far from the particles: {inactive}"
        );
        let d = grid.dims;
        for z in 0..d.z {
            for y in 0..d.y {
                for x in 0..d.x {
                    let q = grid.point(x, y, z);
                    if pos.iter().all(|p| p.distance(q) >= radius * 0.999) {
                        continue;
                    }
                    let g = UVec3::new(x, y, z);
                    for c in [g, g.saturating_sub(UVec3::ONE)] {
                        let i = a.index_of(c).unwrap_or_else(|| panic!("{c} not active"));
                        assert_eq!(a.point(i, &grid), Some(c));
                    }
                }
            }
        }
    }
}
