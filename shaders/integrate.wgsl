// Leapfrog kick and drift with the walls (reference::integrate_one), and the start of
// the leapfrog, v^{-1/2} = v^0 - a^0 dt/2, run once after the first evaluation.
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> particles: array<Particle>;

@compute @workgroup_size(WG)
fn integrate(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let a = particles[i].acc;
    var v = particles[i].vel + a * params.dt;
    var x = particles[i].pos + v * params.dt;
    let e = params.restitution;
    for (var axis = 0u; axis < 3u; axis++) {
        let lo = params.box_min[axis];
        let hi = params.box_max[axis];
        var xa = x[axis];
        var va = v[axis];
        if xa < lo {
            xa = lo + e * (lo - xa);
            if va < 0.0 {
                va *= -e;
            }
        } else if xa > hi {
            xa = hi - e * (xa - hi);
            if va > 0.0 {
                va *= -e;
            }
        }
        // f32::clamp, written with comparisons so that a NaN stays NaN for the guards to see.
        if xa < lo {
            xa = lo;
        }
        if xa > hi {
            xa = hi;
        }
        x[axis] = xa;
        v[axis] = va;
    }
    particles[i].pos = x;
    particles[i].vel = v;
}

@compute @workgroup_size(WG)
fn start(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    particles[i].vel -= particles[i].acc * params.half_dt;
}
