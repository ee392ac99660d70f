// Each boundary particle's density, its static part and sum_i m W_bi over the fluid in the
// 27 cells around it, and its pressure by the fluid's equation of state
// (reference::boundary::boundary_particle_density). Runs after boundary_density, over the
// boundary particles, in place.
#import common
#import kernels
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> sorted_pos: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> boundary: array<BoundaryParticle>;

@compute @workgroup_size(WG)
fn boundary_particle_density(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= arrayLength(&boundary) {
        return;
    }
    let xb = boundary[k].pos;
    var sum = 0.0;
    let b = rows_around(params, xb);
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = segment_slots(params, b, seg);
        for (var i = slots.x; i < slots.y; i++) {
            let d = xb - sorted_pos[i].xyz;
            let r2 = dot(d, d);
            if r2 < params.h2 {
                sum += density_kernel(params, r2);
            }
        }
    }
    let rho = boundary[k].static_density + params.mass * sum;
    boundary[k].density = rho;
    boundary[k].pressure = pressure_of(params, rho);
}
