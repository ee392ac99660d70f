//! Twin of the GPU `reorder` stage (`shaders/reorder.wgsl`): particles gathered into sorted
//! order.

use super::MIN_CHUNK;
use rayon::prelude::*;

/// Gathers `src` into sorted order: `dst[k] = src[order[k]]`.
pub fn reorder<T: Copy + Send + Sync>(order: &[u32], src: &[T], dst: &mut Vec<T>) {
    dst.clear();
    dst.par_extend(
        order
            .par_iter()
            .with_min_len(MIN_CHUNK)
            .map(|&i| src[i as usize]),
    );
}
