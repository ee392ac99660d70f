// DFSPH: each sorted particle's factor 1 / (|sum m grad W|^2 + sum |m grad W|^2) over the
// step's pairs (reference::dfsph_factor), 0 when it has nobody to push; and the pressure the
// last step's solves applied, p = sigma / dt^2 rho^2 (DfsphSolver::snapshot), at the new
// density.
#import common
#import dfsph

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted: array<Particle>;
@group(0) @binding(5) var<uniform> dfsph: DfsphParams;
@group(0) @binding(6) var<storage, read> pair_scale: array<f32>;
@group(0) @binding(7) var<storage, read> pair_ref: array<u32>;
@group(0) @binding(8) var<storage, read> pair_count: array<u32>;
@group(0) @binding(9) var<storage, read_write> control: Control;
@group(0) @binding(10) var<storage, read_write> factor: array<f32>;
@group(0) @binding(11) var<storage, read> pos_delta: array<vec4<f32>>;

@compute @workgroup_size(WG)
fn dfsph_factor(inv: Invocation) {
    let i = invocation_index(inv);
    let n = params.num_particles;
    if i >= n {
        return;
    }
    let xi = pos_delta[i].xyz;
    let m = mirrors_of(params, xi);
    var grad = vec3<f32>(0.0);
    var squares = 0.0;
    for (var k = 0u; k < pair_count[i]; k++) {
        let s = pair_slot(dfsph, n, i, k);
        let w = pair_ref[s];
        let g = pair_scale[s] * pair_offset(m, xi, w, pos_delta[w & PAIR_SLOT_MASK].xyz);
        grad += g;
        squares += dot(g, g);
    }
    let denominator = dot(grad, grad) + squares;
    factor[i] = select(0.0, 1.0 / denominator, denominator > dfsph.tiny);
    let dt = control.dt;
    let rho = sorted[i].density;
    if dt > 0.0 {
        let inv_dt2 = 1.0 / (dt * dt);
        sorted[i].pressure = sorted[i].acc.z * inv_dt2 * rho * rho;
    } else {
        sorted[i].pressure = 0.0;
    }
}
