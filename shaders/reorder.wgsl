// Gathers the particles into sorted order (reorder): `reorder` into the split copy the
// weakly compressible stages read, sorted_pos[k] = (x, density) and sorted_vel[k] = (v, id)
// of particles[order[k]] (layout in common.wgsl); `reorder_whole` into whole Particles,
// sorted_whole[k] = particles[order[k]], for DFSPH, whose passes keep their state in acc.
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> order: array<u32>;
@group(0) @binding(2) var<storage, read> particles: array<Particle>;
@group(0) @binding(3) var<storage, read_write> sorted_pos: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> sorted_vel: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> sorted_whole: array<Particle>;

@compute @workgroup_size(WG)
fn reorder(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= params.num_particles {
        return;
    }
    let q = particles[order[k]];
    sorted_pos[k] = vec4<f32>(q.pos, q.density);
    sorted_vel[k] = sorted_vel_of(q);
}

@compute @workgroup_size(WG)
fn reorder_whole(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= params.num_particles {
        return;
    }
    sorted_whole[k] = particles[order[k]];
}
