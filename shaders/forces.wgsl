// Acceleration of every particle: gravity, pressure, viscosity, and the mirror ghosts of the
// walls when wall_correction is on (reference::forces). Reads the sorted copy (a candidate's
// position and density in one vec4, its velocity in another; the pressure from the density)
// and writes whole particles, acceleration included, to the state buffer: the step ends in
// sorted order.
#import common
#import kernels
#import neighbours

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> sorted_pos: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> sorted_vel: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> particles: array<Particle>;

struct Acc {
    p: vec3<f32>,
    v: vec3<f32>,
}

// The particle whose acceleration is summed.
struct Me {
    i: u32,
    x: vec3<f32>,
    v: vec3<f32>,
    rho: f32,
    p: f32,
}

// reference::forces' pair: the pressure term (times m) and the viscosity term (times
// m mu 45/(pi h^6)) of a neighbour at r = x_i - x_j.
fn pair(acc: ptr<function, Acc>, me: Me, r: vec3<f32>, r2: f32, vj: vec3<f32>, rhoj: f32, pj: f32) {
    let len = sqrt(r2);
    if len > 0.0 {
        (*acc).p += r * (pressure_factor(params, me.p, me.rho, pj, rhoj) * gradient_factor(params, len));
    }
    (*acc).v += (vj - me.v) * viscosity_factor(params, len, me.rho, rhoj);
}

// Adds the pairs of the real particles (`real`) or of their ghosts across mirror `mi` near me,
// in the CPU's order. The ghosts near x_i are the images of the real particles near R(x_i).
fn add_neighbours(acc: ptr<function, Acc>, me: Me, mi: Mirror, real: bool) {
    let b = rows_around(params, select(mirror_position(mi, me.x), me.x, real));
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = segment_slots(params, b, seg);
        for (var j = slots.x; j < slots.y; j++) {
            let oj = sorted_pos[j];
            let xj = oj.xyz;
            let r = me.x - select(mirror_position(mi, xj), xj, real);
            let r2 = dot(r, r);
            if r2 < params.h2 && (!real || j != me.i) {
                let uj = sorted_vel[j].xyz;
                let vj = select(ghost_velocity(params, mi, uj), uj, real);
                pair(acc, me, r, r2, vj, oj.w, pressure_of(params, oj.w));
            }
        }
    }
}

@compute @workgroup_size(WG)
fn forces(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let own = sorted_pos[i];
    let ownv = sorted_vel[i];
    let me = Me(i, own.xyz, ownv.xyz, own.w, pressure_of(params, own.w));
    var acc = Acc(vec3<f32>(0.0), vec3<f32>(0.0));
    add_neighbours(&acc, me, Mirror(vec3<f32>(1.0), vec3<f32>(0.0)), true);
    if params.wall_correction != 0u {
        let m = mirrors_of(params, me.x);
        for (var a = 0u; a < m.count.x; a++) {
            for (var bb = 0u; bb < m.count.y; bb++) {
                for (var d = 0u; d < m.count.z; d++) {
                    if a == 0u && bb == 0u && d == 0u {
                        continue;
                    }
                    add_neighbours(&acc, me, mirror_at(m, a, bb, d), false);
                }
            }
        }
    }
    let a = params.gravity + acc.p * params.mass + acc.v * params.viscosity_coef;
    particles[i] = Particle(me.x, sorted_id(ownv), me.v, me.rho, a, me.p);
}
