//! The uniform neighbour grid of the original program: cells of size h over the box, the
//! cell hash `z + y·dimZ + x·dimY·dimZ`, and the cellStart/cellEnd ranges of the particles
//! sorted by it (the sort is the solver's, [`crate::reference::sort`]), so that a particle's
//! neighbours lie in the 27 cells around it.
//!
//! Because z varies fastest in the hash, the three cells (x, y, z−1..z+1) are one contiguous
//! range of the sorted order: the 27-cell visit is 9 range scans.

use glam::{UVec3, Vec3, Vec3A};
use serde::Serialize;

/// Cell geometry: `dims` cells of edge `cell` from `origin`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Grid {
    /// Lower corner of cell (0, 0, 0) \[m\].
    pub origin: Vec3,
    /// Cell edge \[m\] (≥ h, so 27 cells cover the support).
    pub cell: f32,
    /// Number of cells per axis (each ≥ 1).
    pub dims: UVec3,
}

impl Grid {
    /// Cells of size `h` covering the box `[min, max]`.
    pub fn new(min: Vec3, max: Vec3, h: f32) -> Self {
        let extent = (max - min).max(Vec3::splat(h));
        let dims = (extent / h).ceil().as_uvec3().max(UVec3::ONE);
        Self {
            origin: min,
            cell: h,
            dims,
        }
    }

    /// Total number of cells.
    pub fn num_cells(&self) -> usize {
        self.dims.x as usize * self.dims.y as usize * self.dims.z as usize
    }

    /// Cell of a position; positions outside the grid fall into its border cells.
    #[inline]
    pub fn cell_of(&self, p: Vec3) -> UVec3 {
        let c = ((p - self.origin) / self.cell).floor();
        let max = (self.dims - UVec3::ONE).as_vec3();
        // NaN compares false and is sent to 0 by `max`, so every position gets a valid cell.
        c.max(Vec3::ZERO).min(max).as_uvec3()
    }

    /// The original program's hash: z + y·dimZ + x·dimY·dimZ.
    #[inline]
    pub fn hash(&self, c: UVec3) -> u32 {
        c.z + c.y * self.dims.z + c.x * self.dims.y * self.dims.z
    }

    /// Hash of the cell holding `p`.
    #[inline]
    pub fn hash_of(&self, p: Vec3) -> u32 {
        self.hash(self.cell_of(p))
    }
}

/// Particles sorted by cell: `order[k]` is the particle at sorted position k, and the particles
/// of cell `c` sit at sorted positions `cell_start[c]..cell_end[c]` (empty: start == end).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellIndex {
    /// Particle index at each sorted position.
    pub order: Vec<u32>,
    /// First sorted position of each cell.
    pub cell_start: Vec<u32>,
    /// One past the last sorted position of each cell.
    pub cell_end: Vec<u32>,
}

/// Calls `f(k)` for every sorted position k in the 27 cells around `cell`, as 9 contiguous
/// ranges (z fastest). Visits each candidate once, the particle itself included.
#[inline]
pub fn for_each_candidate(grid: &Grid, index: &CellIndex, cell: UVec3, mut f: impl FnMut(usize)) {
    let lo = cell.saturating_sub(UVec3::ONE);
    let hi = (cell + UVec3::ONE).min(grid.dims - UVec3::ONE);
    for x in lo.x..=hi.x {
        for y in lo.y..=hi.y {
            let first = grid.hash(UVec3::new(x, y, lo.z)) as usize;
            let last = grid.hash(UVec3::new(x, y, hi.z)) as usize;
            let (s, e) = (index.cell_start[first], index.cell_end[last]);
            for k in s..e {
                f(k as usize);
            }
        }
    }
}

/// Brute-force neighbour list (indices j ≠ i with |x_i − x_j| < h), for tests.
pub fn brute_force_neighbours(pos: &[Vec3A], i: usize, h: f32) -> Vec<u32> {
    let h2 = h * h;
    (0..pos.len())
        .filter(|&j| j != i && (pos[i] - pos[j]).length_squared() < h2)
        .map(|j| j as u32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_is_the_originals() {
        let g = Grid {
            origin: Vec3::ZERO,
            cell: 1.0,
            dims: UVec3::new(4, 5, 6),
        };
        assert_eq!(g.hash(UVec3::new(1, 2, 3)), 3 + 2 * 6 + 6 * 5);
        assert_eq!(g.hash(UVec3::new(3, 4, 5)) as usize, g.num_cells() - 1);
        assert_eq!(g.cell_of(Vec3::new(-5.0, 2.5, 99.0)), UVec3::new(0, 2, 5));
        assert_eq!(g.cell_of(Vec3::NAN), UVec3::ZERO);
    }
}
