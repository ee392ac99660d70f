//! Twin of the GPU `hash` stage (`shaders/hash.wgsl`): each particle's cell hash, and the
//! per-cell counts (the GPU's histogram; its per-particle arrival slots are an atomic order
//! that only the GPU scatter needs, so the twin has none).

use super::MIN_CHUNK;
use crate::grid::Grid;
use glam::Vec3A;
use rayon::prelude::*;

/// Cell hash of every particle.
pub fn hash(grid: &Grid, pos: &[Vec3A], hashes: &mut Vec<u32>) {
    hashes.clear();
    hashes.par_extend(
        pos.par_iter()
            .with_min_len(MIN_CHUNK)
            .map(|&p| grid.hash_of(p.into())),
    );
}

/// The number of particles in each of `num_cells` cells, from their hashes.
pub fn count(hashes: &[u32], num_cells: usize, counts: &mut Vec<u32>) {
    counts.clear();
    counts.resize(num_cells, 0);
    for &h in hashes {
        counts[h as usize] += 1;
    }
}
