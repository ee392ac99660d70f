// The force of the fluid on each boundary particle, -m sum_i (its pair accelerations), its
// pressure and friction parts apart (reference::boundary::boundary_reaction): from the
// boundary's side with the same pair function, so action and reaction are the same numbers.
// Over the boundary particles, in place; the host sums them per body.
#import common
#import kernels
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> sorted_pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> sorted_vel: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> boundary: array<BoundaryParticle>;

@compute @workgroup_size(WG)
fn boundary_reaction(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= arrayLength(&boundary) {
        return;
    }
    let o = boundary[k];
    var sp = vec3<f32>(0.0);
    var sf = vec3<f32>(0.0);
    let b = rows_around(params, o.pos);
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = segment_slots(params, b, seg);
        for (var i = slots.x; i < slots.y; i++) {
            let q = sorted_pos[i];
            let r = q.xyz - o.pos;
            let r2 = dot(r, r);
            if r2 < params.h2 {
                let f = boundary_pair(params, r, r2, sorted_vel[i].xyz, q.w, pressure_of(params, q.w), o.psi, o.vel, o.density, o.pressure);
                sp += f.pressure;
                sf += f.friction;
            }
        }
    }
    boundary[k].pressure_force = -sp * params.mass;
    boundary[k].friction_force = -sf * params.mass;
}
