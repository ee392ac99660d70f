// Gathers the particles into sorted order: sorted[k] = particles[order[k]] (reorder).
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> order: array<u32>;
@group(0) @binding(2) var<storage, read> particles: array<Particle>;
@group(0) @binding(3) var<storage, read_write> sorted: array<Particle>;

@compute @workgroup_size(WG)
fn reorder(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= params.num_particles {
        return;
    }
    sorted[k] = particles[order[k]];
}
