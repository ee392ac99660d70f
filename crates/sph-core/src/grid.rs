//! The uniform neighbour grid of the original program: cells of size h over the box, the
//! cell hash `z + y·dimZ + x·dimY·dimZ`, and the cellStart/cellEnd ranges of the particles
//! sorted by it (the sort is the solver's, [`crate::reference::sort`]), so that a particle's
//! neighbours lie in the 27 cells around it.
//!
//! Because z varies fastest in the hash, the three cells (x, y, z−1..z+1) are one contiguous
//! range of the sorted order: the 27-cell visit is 9 range scans.
//!
//! A box much larger than its fluid (a puddle in a room) would need far more cells than
//! particles, so [`Grid::for_particles`] hashes it instead: z is cut into slabs of
//! [`HASHED_SLAB`] cells, and each block of one (x, y) column and one slab goes to one of
//! [`Grid::columns`] bucket blocks (an odd number) by its original index `y + x·dimY +
//! s·dimX·dimY` modulo that number, which keeps neighbouring blocks next to each other in
//! memory as the original hash does; cell c's bucket is `c.z mod slab + slab·block(x, y, c.z /
//! slab)`. A
//! z-range of 3 cells lies in one or two slabs, so the visit is 9 rows of one or two range
//! scans. A bucket block may hold the particles of far-apart blocks, which the solvers'
//! `r < h` test drops, and a bucket block that two of the visit's blocks share is visited at
//! the first. A box that needs at most [`DENSE_CELLS_PER_PARTICLE`] cells a particle keeps the
//! original hash exactly (one slab of dimZ cells, one bucket block per column).

use glam::{UVec3, Vec3, Vec3A};
use serde::Serialize;

/// Most cells a particle for which [`Grid::for_particles`] keeps one bucket per cell (the
/// original hash); a sparser box hashes its blocks into half to all of this many buckets a
/// particle. Each bucket costs the solvers 12 bytes (count, start, end).
pub const DENSE_CELLS_PER_PARTICLE: usize = 2;

/// Fewest buckets of a hashed grid (768 KiB of ranges): a box of fewer cells stays dense, so
/// small scenes keep the original hash, and tiny scenes in huge boxes still spread out.
pub const MIN_HASHED_BUCKETS: usize = 1 << 16;

/// Cells along z in a block of a hashed grid: a 3-cell z-range crosses a slab boundary in a
/// quarter of the rows, and a block's empty cells waste at most 7 buckets.
pub const HASHED_SLAB: u32 = 8;

/// Cell geometry: `dims` cells of edge `cell` from `origin`; their blocks of `slab` cells
/// along z in `columns` bucket blocks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Grid {
    /// Lower corner of cell (0, 0, 0) \[m\].
    pub origin: Vec3,
    /// Cell edge \[m\] (≥ h, so 27 cells cover the support).
    pub cell: f32,
    /// Number of cells per axis (each ≥ 1).
    pub dims: UVec3,
    /// Cells along z in a block: `dims.z` when dense, at most [`HASHED_SLAB`] when hashed.
    pub slab: u32,
    /// Bucket blocks: `dims.x·dims.y` when dense (one per column, the original hash), else a
    /// odd number.
    pub columns: u32,
}

impl Grid {
    /// Cells of size `h` covering the box `[min, max]`, one bucket per cell (the original
    /// program's grid).
    pub fn new(min: Vec3, max: Vec3, h: f32) -> Self {
        let extent = (max - min).max(Vec3::splat(h));
        let dims = (extent / h).ceil().as_uvec3().max(UVec3::ONE);
        Self {
            origin: min,
            cell: h,
            dims,
            slab: dims.z,
            columns: dims.x.saturating_mul(dims.y),
        }
    }

    /// The grid of `n` particles in the box: dense while the box needs at most
    /// [`DENSE_CELLS_PER_PARTICLE`] cells a particle, else hashed into half to all of that
    /// many buckets a particle, so that memory follows the particles, not the box.
    pub fn for_particles(min: Vec3, max: Vec3, h: f32, n: usize) -> Self {
        let dense = Self::new(min, max, h);
        let budget = (DENSE_CELLS_PER_PARTICLE * n).max(MIN_HASHED_BUCKETS);
        if dense.dense_cells() <= budget as u64 {
            return dense;
        }
        let slab = HASHED_SLAB.min(dense.dims.z) as usize;
        dense.hashed((budget / slab).max(1) as u32)
    }

    /// This grid hashed into `blocks` bucket blocks (made odd, so that the even strides of
    /// a box's rows do not fold onto each other) of [`HASHED_SLAB`] cells along z, or of
    /// `dims.z` where that is fewer.
    pub fn hashed(self, blocks: u32) -> Self {
        Self {
            slab: HASHED_SLAB.min(self.dims.z),
            columns: blocks | 1,
            ..self
        }
    }

    /// Whether blocks share buckets (the grid is not the original one).
    #[inline]
    pub fn is_hashed(&self) -> bool {
        self.slab != self.dims.z || self.columns != self.dims.x.saturating_mul(self.dims.y)
    }

    /// Whether two blocks of one 27-cell box can share a bucket block, so that a search must
    /// skip the repeat ([`for_each_candidate`] always checks; the GPU checks only where this
    /// holds). The blocks of a box lie within `dims.x·dims.y + 2·dims.y + 2` of each other
    /// in original index (two columns apart in x and y, one slab in z), and two original
    /// indices share a bucket block only when they differ by a multiple of
    /// [`Grid::columns`]: with more bucket blocks than that span, none repeats.
    pub fn may_repeat(&self) -> bool {
        let plane = self.dims.x as u64 * self.dims.y as u64;
        self.is_hashed() && (self.columns as u64) <= plane + 2 * self.dims.y as u64 + 2
    }

    /// Cells of the box, `dims.x·dims.y·dims.z`, whatever the buckets.
    pub fn dense_cells(&self) -> u64 {
        self.dims.as_u64vec3().element_product()
    }

    /// Buckets: the length of the per-cell arrays (the number of cells when dense).
    pub fn num_cells(&self) -> usize {
        self.columns as usize * self.slab as usize
    }

    /// The bucket block of column (x, y)'s slab `s`: the original column `y + x·dimY` when
    /// dense, else the block's original index `y + x·dimY + s·dimX·dimY` modulo
    /// [`Grid::columns`].
    #[inline]
    pub fn block(&self, x: u32, y: u32, s: u32) -> u32 {
        let column = y.wrapping_add(x.wrapping_mul(self.dims.y));
        if !self.is_hashed() {
            return column;
        }
        let original = column.wrapping_add(s.wrapping_mul(self.dims.x.wrapping_mul(self.dims.y)));
        original % self.columns
    }

    /// Cell of a position; positions outside the grid fall into its border cells.
    #[inline]
    pub fn cell_of(&self, p: Vec3) -> UVec3 {
        let c = ((p - self.origin) / self.cell).floor();
        let max = (self.dims - UVec3::ONE).as_vec3();
        // NaN compares false and is sent to 0 by `max`, so every position gets a valid cell.
        c.max(Vec3::ZERO).min(max).as_uvec3()
    }

    /// The bucket of cell `c`: `c.z mod slab + slab·block(x, y, c.z / slab)`, which is the
    /// original program's z + y·dimZ + x·dimY·dimZ on a dense grid.
    #[inline]
    pub fn hash(&self, c: UVec3) -> u32 {
        c.z % self.slab + self.slab * self.block(c.x, c.y, c.z / self.slab)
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

/// Calls `f(k)` for every sorted position k in the 27 cells around `cell`, as 9 rows (x
/// outer, y inner) of contiguous z-ranges: one range on a dense grid, one per slab the range
/// crosses (its parts) on a hashed one. Visits each candidate once, the particle itself
/// included; on a hashed grid the candidates also include particles of far blocks that share a
/// bucket block (beyond h). Two blocks of the visit that share a bucket block cover the same
/// buckets if they are the same part (lower or upper slab), disjoint ones if not, so a
/// (bucket block, part) already visited is skipped.
#[inline]
pub fn for_each_candidate(grid: &Grid, index: &CellIndex, cell: UVec3, mut f: impl FnMut(usize)) {
    let lo = cell.saturating_sub(UVec3::ONE);
    let hi = (cell + UVec3::ONE).min(grid.dims - UVec3::ONE);
    let hashed = grid.is_hashed();
    let first_slab = lo.z / grid.slab;
    let parts = hi.z / grid.slab - first_slab + 1;
    let mut seen = [0u32; 18];
    let mut visited = 0;
    for x in lo.x..=hi.x {
        for y in lo.y..=hi.y {
            for part in 0..parts {
                let s = first_slab + part;
                let z0 = lo.z.max(s * grid.slab);
                let z1 = hi.z.min((s + 1) * grid.slab - 1);
                let block = grid.block(x, y, s);
                if hashed {
                    let key = 2 * block + part;
                    if seen[..visited].contains(&key) {
                        continue;
                    }
                    seen[visited] = key;
                    visited += 1;
                }
                let base = grid.slab * block;
                let first = (base + z0 % grid.slab) as usize;
                let last = (base + z1 % grid.slab) as usize;
                for k in index.cell_start[first]..index.cell_end[last] {
                    f(k as usize);
                }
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
        let g = Grid::new(Vec3::ZERO, Vec3::new(4.0, 5.0, 6.0), 1.0);
        assert!(!g.is_hashed());
        assert_eq!(g.hash(UVec3::new(1, 2, 3)), 3 + 2 * 6 + 6 * 5);
        assert_eq!(g.hash(UVec3::new(3, 4, 5)) as usize, g.num_cells() - 1);
        assert_eq!(g.cell_of(Vec3::new(-5.0, 2.5, 99.0)), UVec3::new(0, 2, 5));
        assert_eq!(g.cell_of(Vec3::NAN), UVec3::ZERO);
    }

    /// Candidates of every particle of a cloud, against brute force: each neighbour within h
    /// exactly once, on the dense grid and on hashed ones down to a single column bucket.
    #[test]
    fn hashed_grids_find_every_neighbour_once() {
        let (min, max, h) = (Vec3::new(-0.3, 0.0, 0.1), Vec3::new(2.1, 1.3, 2.1), 0.1);
        // An irregular cloud (an LCG; clustered so that cells hold several particles).
        let mut state = 0x2545_f491_u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        let pos: Vec<Vec3A> = (0..900)
            .map(|i| {
                // The clusters cross the slab boundaries of a hashed grid (z cells 8, 16).
                let centre =
                    Vec3::new(0.2 + 0.5 * (i % 4) as f32, 0.4, 0.4 + 0.45 * (i % 4) as f32);
                let p = centre + Vec3::new(next(), next(), next()) * 0.35 - 0.17;
                Vec3A::from(p.clamp(min, max))
            })
            .collect();
        let dense = Grid::new(min, max, h);
        let grids = [dense, dense.hashed(400), dense.hashed(7), dense.hashed(1)];
        for grid in grids {
            let hashes: Vec<u32> = pos.iter().map(|&p| grid.hash_of(p.into())).collect();
            assert!(hashes.iter().all(|&b| (b as usize) < grid.num_cells()));
            let mut index = CellIndex::default();
            crate::reference::sort(&hashes, grid.num_cells(), &mut index, &mut Vec::new());
            for i in (0..pos.len()).step_by(7) {
                let mut found = Vec::new();
                for_each_candidate(&grid, &index, grid.cell_of(pos[i].into()), |k| {
                    let j = index.order[k];
                    if j as usize != i && (pos[i] - pos[j as usize]).length_squared() < h * h {
                        found.push(j);
                    }
                });
                let mut sorted = found.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(
                    sorted.len(),
                    found.len(),
                    "a neighbour visited twice ({} columns)",
                    grid.columns
                );
                assert_eq!(
                    sorted,
                    brute_force_neighbours(&pos, i, h),
                    "particle {i}, {} columns",
                    grid.columns
                );
            }
        }
    }

    /// Where [`Grid::may_repeat`] is false, no 27-cell box holds two segments of one bucket
    /// block and part (the GPU then skips the check); on the grids where it is true, some do.
    #[test]
    fn repeats_happen_only_where_the_grid_says_they_may() {
        let boxes = |grid: &Grid| {
            let mut repeats = 0;
            for x in 0..grid.dims.x {
                for y in 0..grid.dims.y {
                    for z in 0..grid.dims.z {
                        let c = UVec3::new(x, y, z);
                        let lo = c.saturating_sub(UVec3::ONE);
                        let hi = (c + UVec3::ONE).min(grid.dims - UVec3::ONE);
                        let first = lo.z / grid.slab;
                        let parts = hi.z / grid.slab - first + 1;
                        let mut keys = vec![];
                        for x in lo.x..=hi.x {
                            for y in lo.y..=hi.y {
                                for part in 0..parts {
                                    keys.push(2 * grid.block(x, y, first + part) + part);
                                }
                            }
                        }
                        let n = keys.len();
                        keys.sort_unstable();
                        keys.dedup();
                        repeats += n - keys.len();
                    }
                }
            }
            repeats
        };
        let dense = Grid::new(Vec3::ZERO, Vec3::new(2.3, 0.7, 3.1), 0.1);
        assert!(!dense.may_repeat());
        let plane = dense.dims.x * dense.dims.y;
        let mut seen = [false; 2];
        for blocks in [
            1,
            7,
            31,
            plane - 3,
            plane + 2 * dense.dims.y + 1,
            plane + 2 * dense.dims.y + 3,
            3 * plane,
        ] {
            let g = dense.hashed(blocks);
            let r = boxes(&g);
            if !g.may_repeat() {
                assert_eq!(r, 0, "{} bucket blocks", g.columns);
            }
            seen[g.may_repeat() as usize] = true;
            if g.columns == 1 {
                assert!(g.may_repeat() && r > 0, "one bucket block: {r} repeats");
            }
        }
        assert_eq!(seen, [true, true]);
    }

    /// A puddle in a room gets buckets in proportion to its particles; a fitted box keeps the
    /// original hash.
    #[test]
    fn sparse_boxes_hash_their_columns_and_fitted_ones_do_not() {
        let fitted = Grid::for_particles(Vec3::ZERO, Vec3::new(0.5, 0.5, 0.5), 0.01, 1_000_000);
        assert!(!fitted.is_hashed());
        assert_eq!(fitted.num_cells(), 125_000);
        let room = Grid::for_particles(Vec3::ZERO, Vec3::new(10.0, 10.0, 2.0), 0.01, 1_000_000);
        assert!(room.is_hashed());
        assert_eq!(room.dense_cells(), 200_000_000);
        let per_particle = room.num_cells() as f64 / 1e6;
        assert!(
            (1.99..2.01).contains(&per_particle),
            "{per_particle} buckets a particle"
        );
        assert!(room.columns % 2 == 1 && room.slab == HASHED_SLAB);
        // Within a slab, consecutive z are consecutive buckets.
        let c = UVec3::new(640, 377, 12);
        assert_eq!(room.hash(c + UVec3::Z), room.hash(c) + 1);
        assert_eq!(room.hash(c + 3 * UVec3::Z) % HASHED_SLAB, 7);
    }
}
