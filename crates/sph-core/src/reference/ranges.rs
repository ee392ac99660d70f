//! Twin of the GPU `ranges` stage (`shaders/ranges.wgsl`): each cell's end, start + count (an
//! empty cell has start == end).

/// `cell_end[c] = cell_start[c] + counts[c]`.
pub fn ranges(cell_start: &[u32], counts: &[u32], cell_end: &mut Vec<u32>) {
    cell_end.clear();
    cell_end.extend(cell_start.iter().zip(counts).map(|(s, n)| s + n));
}
