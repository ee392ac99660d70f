// Counting-sort scatter, deterministic: `bucket` drops each particle into its cell's range at
// its arrival slot (atomic order); `rank` then gives each particle its rank among the cell's
// particles by index, so order[cell_start + rank] is the stable counting sort of the CPU twin
// (reference::scatter) whatever order the atomics ran in. A cell of n particles costs n reads
// per particle: cells hold a handful of particles in a fluid. A cell's end is the next cell's
// start (the scan is exclusive; the last cell ends at the particle count), so neither entry
// point binds `counts`: each keeps to four storage buffers, the downlevel limit
// (`Limits::downlevel_defaults`).
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> hashes: array<u32>;
@group(0) @binding(2) var<storage, read> slot: array<u32>;
@group(0) @binding(3) var<storage, read> cell_start: array<u32>;
@group(0) @binding(5) var<storage, read_write> bucket: array<u32>;
@group(0) @binding(6) var<storage, read_write> order: array<u32>;

@compute @workgroup_size(WG)
fn fill_buckets(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    bucket[cell_start[hashes[i]] + slot[i]] = i;
}

@compute @workgroup_size(WG)
fn rank(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let h = hashes[i];
    let start = cell_start[h];
    var end = params.num_particles;
    if h + 1u < params.num_cells {
        end = cell_start[h + 1u];
    }
    var r = 0u;
    for (var k = start; k < end; k++) {
        r += select(0u, 1u, bucket[k] < i);
    }
    order[start + r] = i;
}
