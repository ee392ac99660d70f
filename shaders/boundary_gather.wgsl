// After the moving bodies' boundary particles were placed and sorted (boundary_place, then
// the fluid's hash, scan and scatter over their proxies): `gather` puts them in the new cell
// order (reference::reorder), `cells` packs each bucket's range (reference::ranges) as the
// boundary stages read it.
#import common
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> order: array<u32>;
// cell_start is shared/neighbours.wgsl's (binding 2).
@group(0) @binding(11) var<storage, read> counts: array<u32>;
@group(0) @binding(10) var<storage, read_write> cells: array<vec2<u32>>;
@group(0) @binding(6) var<storage, read_write> boundary: array<BoundaryParticle>;
@group(0) @binding(8) var<storage, read> next: array<BoundaryParticle>;

@compute @workgroup_size(WG)
fn gather(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= arrayLength(&boundary) {
        return;
    }
    boundary[k] = next[order[k]];
}

@compute @workgroup_size(WG)
fn cells_of(inv: Invocation) {
    let c = invocation_index(inv);
    if c >= params.num_cells {
        return;
    }
    cells[c] = vec2<u32>(cell_start[c], cell_start[c] + counts[c]);
}
