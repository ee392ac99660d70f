//! Twin of the GPU `scatter` stage (`shaders/scatter.wgsl`): the stable counting-sort order,
//! `order[k]` the particle at sorted position k, ties in particle-index order (which the GPU's
//! rank pass restores whatever order its atomics ran in).

/// The sorted order from each particle's cell hash and each cell's first slot.
pub fn scatter(hashes: &[u32], cell_start: &[u32], order: &mut Vec<u32>) {
    order.clear();
    order.resize(hashes.len(), 0);
    // In particle order through a running cursor per cell: stable by construction.
    let mut cursor = cell_start.to_vec();
    for (i, &h) in hashes.iter().enumerate() {
        let slot = &mut cursor[h as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
}
