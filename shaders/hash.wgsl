// Cell hash and histogram: hashes[i] = hash of particle i's cell, counts[hash] += 1.
// `slot` is the particle's arrival order within its cell (atomic order, not deterministic);
// the scatter pass only uses it to place particles into a cell's bucket, and ranks them by
// index there. `clear_counts` zeroes `counts` first (a dispatch, so that a whole step can be
// recorded in one compute pass).
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> particles: array<Particle>;
@group(0) @binding(2) var<storage, read_write> hashes: array<u32>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> slot: array<u32>;

@compute @workgroup_size(WG)
fn hash_count(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let h = cell_hash(params, cell_of(params, particles[i].pos));
    hashes[i] = h;
    slot[i] = atomicAdd(&counts[h], 1u);
}

@compute @workgroup_size(WG)
fn clear_counts(inv: Invocation) {
    let c = invocation_index(inv);
    if c < params.num_cells {
        atomicStore(&counts[c], 0u);
    }
}
