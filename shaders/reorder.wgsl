// Gathers the particles into sorted order: sorted[k] = particles[order[k]] (reorder).
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> order: array<u32>;
@group(0) @binding(2) var<storage, read> particles: array<Particle>;
@group(0) @binding(3) var<storage, read_write> sorted: array<Particle>;

@compute @workgroup_size(WG)
fn reorder(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let k = global_index(wg, nwg, lid);
    if k >= params.num_particles {
        return;
    }
    sorted[k] = particles[order[k]];
}
