// Acceleration of every particle: gravity, pressure, viscosity, and the mirror ghosts of the
// walls when wall_correction is on (reference::passes::forces). Reads the sorted particles and
// writes them, acceleration included, to the state buffer: the step ends in sorted order.
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> sorted: array<Particle>;
@group(0) @binding(2) var<storage, read> cell_start: array<u32>;
@group(0) @binding(3) var<storage, read> cell_end: array<u32>;
@group(0) @binding(4) var<storage, read_write> particles: array<Particle>;

struct Acc {
    p: vec3<f32>,
    v: vec3<f32>,
}

// passes::pair: the pressure term (times m) and the viscosity term (times m mu 45/(pi h^6)).
fn pair(
    acc: ptr<function, Acc>,
    r: vec3<f32>,
    r2: f32,
    vi: vec3<f32>,
    rhoi: f32,
    pi: f32,
    vj: vec3<f32>,
    rhoj: f32,
    pj: f32,
) {
    let len = sqrt(r2);
    if len > 0.0 {
        if params.formulation == FORMULATION_CLASSIC {
            let d = params.h - len;
            let sym = (pi + pj) / (2.0 * rhoi * rhoj);
            (*acc).p += r * (sym * (params.gradient_coef * d * d / len));
        } else {
            let q = len / params.h;
            let w = 1.0 - q;
            let sym = pi / (rhoi * rhoi) + pj / (rhoj * rhoj);
            (*acc).p += r * (sym * (params.gradient_coef * w * w * w));
        }
    }
    (*acc).v += (vj - vi) * ((params.h - len) / (rhoi * rhoj));
}

@compute @workgroup_size(WG)
fn forces(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = global_index(wg, nwg, lid);
    if i >= params.num_particles {
        return;
    }
    var me = sorted[i];
    let xi = me.pos;
    let vi = me.vel;
    let rhoi = me.density;
    let pi = me.pressure;
    var acc = Acc(vec3<f32>(0.0), vec3<f32>(0.0));
    {
        let b = cell_box(params, cell_of(params, xi));
        for (var x = b.lo.x; x <= b.hi.x; x++) {
            for (var y = b.lo.y; y <= b.hi.y; y++) {
                let first = cell_hash(params, vec3<u32>(x, y, b.lo.z));
                let last = cell_hash(params, vec3<u32>(x, y, b.hi.z));
                let e = cell_end[last];
                for (var j = cell_start[first]; j < e; j++) {
                    let r = xi - sorted[j].pos;
                    let r2 = dot(r, r);
                    if r2 < params.h2 && j != i {
                        let o = sorted[j];
                        pair(&acc, r, r2, vi, rhoi, pi, o.vel, o.density, o.pressure);
                    }
                }
            }
        }
    }
    if params.wall_correction != 0u {
        let m = mirrors_of(params, xi);
        for (var a = 0u; a < m.count.x; a++) {
            for (var bb = 0u; bb < m.count.y; bb++) {
                for (var d = 0u; d < m.count.z; d++) {
                    if a == 0u && bb == 0u && d == 0u {
                        continue;
                    }
                    let mi = mirror_at(m, a, bb, d);
                    let b = cell_box(params, cell_of(params, mirror_position(mi, xi)));
                    for (var x = b.lo.x; x <= b.hi.x; x++) {
                        for (var y = b.lo.y; y <= b.hi.y; y++) {
                            let first = cell_hash(params, vec3<u32>(x, y, b.lo.z));
                            let last = cell_hash(params, vec3<u32>(x, y, b.hi.z));
                            let e = cell_end[last];
                            for (var j = cell_start[first]; j < e; j++) {
                                let r = xi - mirror_position(mi, sorted[j].pos);
                                let r2 = dot(r, r);
                                if r2 < params.h2 {
                                    let o = sorted[j];
                                    pair(&acc, r, r2, vi, rhoi, pi, ghost_velocity(params, mi, o.vel), o.density, o.pressure);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    me.acc = params.gravity + acc.p * params.mass + acc.v * params.viscosity_coef;
    particles[i] = me;
}
