// cellStart / cellEnd: the scan gave each cell's first sorted slot; its end is start + count
// (an empty cell has start == end).
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> cell_start: array<u32>;
@group(0) @binding(2) var<storage, read> counts: array<u32>;
@group(0) @binding(3) var<storage, read_write> cell_end: array<u32>;

@compute @workgroup_size(WG)
fn ranges(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let c = global_index(wg, nwg, lid);
    if c >= params.num_cells {
        return;
    }
    cell_end[c] = cell_start[c] + counts[c];
}
