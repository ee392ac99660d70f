// DFSPH: the non-pressure acceleration a = g + viscosity over the step's pairs
// (reference::dfsph_forces), each workgroup's fastest |v + a dt_prev| for the CFL step
// (dfsph_check's choose_dt), and, after the divergence solve, the step's pressure sum
// sigma = kappa + applied (acc.z). `speed_start` is the first evaluation's |v + g dt_cap|.
#import common
#import kernels
#import dfsph

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted: array<Particle>;
@group(0) @binding(5) var<uniform> dfsph: DfsphParams;
@group(0) @binding(7) var<storage, read> pair_ref: array<u32>;
@group(0) @binding(8) var<storage, read> pair_count: array<u32>;
@group(0) @binding(9) var<storage, read_write> control: Control;
@group(0) @binding(12) var<storage, read_write> partials: array<f32>;
@group(0) @binding(13) var<storage, read> applied: array<f32>;
@group(0) @binding(14) var<storage, read_write> accel: array<vec4<f32>>;

fn speed(w: vec3<f32>) -> f32 {
    return sqrt(dot(w, w));
}

fn write_partial(inv: Invocation, s: f32) {
    let m = fold_max(inv.lid, s);
    let w = workgroup_number(inv.wg, inv.nwg);
    if inv.lid == 0u && w < dfsph.num_partials {
        partials[w] = m;
    }
}

@compute @workgroup_size(WG)
fn dfsph_forces(inv: Invocation) {
    let i = invocation_index(inv);
    let n = params.num_particles;
    var s = 0.0;
    if i < n {
        let vi = sorted[i].vel;
        let rhoi = sorted[i].density;
        let xi = sorted[i].pos;
        let m = mirrors_of(params, xi);
        var f_v = vec3<f32>(0.0);
        for (var k = 0u; k < pair_count[i]; k++) {
            let w = pair_ref[pair_slot(dfsph, n, i, k)];
            let o = sorted[w & PAIR_SLOT_MASK];
            let vj = pair_friction_image(params, pair_mirror_bits(w), o.vel);
            // |x_i - x_j| as the search took it (sqrt of the same dot).
            let r = pair_offset(m, xi, w, o.pos);
            f_v += (vj - vi) * viscosity_factor(params, sqrt(dot(r, r)), rhoi, o.density);
        }
        let a = params.gravity + f_v * params.viscosity_coef;
        accel[i] = vec4<f32>(a, 0.0);
        s = speed(vi + a * control.dt);
        if dfsph.divergence != 0u {
            sorted[i].acc.z = sorted[i].acc.y + applied[i];
        }
    }
    write_partial(inv, s);
}

@compute @workgroup_size(WG)
fn speed_start(inv: Invocation) {
    let i = invocation_index(inv);
    var s = 0.0;
    if i < params.num_particles {
        s = speed(sorted[i].vel + params.gravity * dfsph.dt_cap);
    }
    write_partial(inv, s);
}
