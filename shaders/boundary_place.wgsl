// Moving bodies' boundary particles at the step's time (Boundary::move_to's placement): each
// at pose(t) of its place at t = 0 with the body's velocity there (the pose an f32 matrix the
// host computed from Motion::pose(t) in f64), copied with the rest of the particle into
// `next`, and its position into the proxy particles that the fluid's hash, scan and scatter
// sort over the same grid; boundary_gather then gathers `next` in the new order.
#import common
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> proxy: array<Particle>;
@group(0) @binding(6) var<storage, read> boundary: array<BoundaryParticle>;
@group(0) @binding(8) var<storage, read_write> next: array<BoundaryParticle>;

@compute @workgroup_size(WG)
fn boundary_place(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= bparams.count {
        return;
    }
    var q = boundary[k];
    let body = bparams.body[q.body];
    if body.linear.w != 0.0 {
        let now = body_apply(body, q.rest);
        q.pos = now;
        q.vel = body_velocity(body, now);
    }
    next[k] = q;
    proxy[k].pos = q.pos;
}
