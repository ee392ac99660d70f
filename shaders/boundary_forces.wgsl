// The obstacles' pressure and friction accelerations on every fluid particle, added to the
// acceleration forces wrote (reference::boundary::boundary_forces). Runs after forces, in
// place on the state buffer (which forces left in sorted order, v^{n-1/2} as the fluid's
// viscosity sees it).
#import common
#import kernels
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(4) var<storage, read_write> particles: array<Particle>;
@group(0) @binding(6) var<storage, read> boundary: array<BoundaryParticle>;

@compute @workgroup_size(WG)
fn boundary_forces(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let q = particles[i];
    var sum = vec3<f32>(0.0);
    let b = rows_around(params, q.pos);
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = boundary_segment_slots(params, b, seg);
        for (var k = slots.x; k < slots.y; k++) {
            let o = boundary[k];
            let r = q.pos - o.pos;
            let r2 = dot(r, r);
            if r2 < params.h2 {
                let f = boundary_pair(params, r, r2, q.vel, q.density, q.pressure, o.psi, o.vel, o.density, o.pressure);
                sum += f.pressure + f.friction;
            }
        }
    }
    particles[i].acc = q.acc + sum;
}
