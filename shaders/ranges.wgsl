// cellStart / cellEnd: the scan gave each cell's first sorted slot; its end is start + count
// (an empty cell has start == end).
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> cell_start: array<u32>;
@group(0) @binding(2) var<storage, read> counts: array<u32>;
@group(0) @binding(3) var<storage, read_write> cell_end: array<u32>;

@compute @workgroup_size(WG)
fn ranges(inv: Invocation) {
    let c = invocation_index(inv);
    if c >= params.num_cells {
        return;
    }
    cell_end[c] = cell_start[c] + counts[c];
}
