// The obstacles' share of every fluid particle's density, rho_i += sum_b psi_b W_ib over the
// boundary particles in the 27 cells around it (its pressure follows: readers take
// pressure_of(density)), and the `near` flag keep_out reads
// (reference::boundary::boundary_density). Runs after density, in place on the sorted copy.
#import common
#import kernels
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted_pos: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> near: array<u32>;
@group(0) @binding(6) var<storage, read> boundary: array<BoundaryParticle>;

@compute @workgroup_size(WG)
fn boundary_density(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let xi = sorted_pos[i].xyz;
    var sum = 0.0;
    let b = rows_around(params, xi);
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = boundary_segment_slots(params, b, seg);
        for (var k = slots.x; k < slots.y; k++) {
            let d = xi - boundary[k].pos;
            let r2 = dot(d, d);
            if r2 < params.h2 {
                sum += boundary[k].psi * density_kernel(params, r2);
            }
        }
    }
    near[i] = select(0u, 1u, sum > 0.0);
    if sum > 0.0 {
        sorted_pos[i].w = sorted_pos[i].w + sum;
    }
}
