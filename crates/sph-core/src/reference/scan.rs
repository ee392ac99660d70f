//! Twin of the GPU `scan` stage (`shaders/scan.wgsl`): the exclusive prefix sum of the cell
//! counts, each cell's first sorted slot.

/// `start[c] = Σ_{k<c} counts[k]` (wrapping, as the GPU).
pub fn scan(counts: &[u32], start: &mut Vec<u32>) {
    start.clear();
    start.reserve(counts.len());
    let mut sum = 0u32;
    for &n in counts {
        start.push(sum);
        sum = sum.wrapping_add(n);
    }
}
