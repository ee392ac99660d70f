// DFSPH: one pressure iteration's density rate D rho_i/Dt = sum m (v_i - v_j) . grad W_ij over
// the step's pairs (the ghosts with the free-slip image), each particle's pressure value
// delta_i and its error share, and each workgroup's sum of the shares
// (reference::dfsph_rate; the shares folded as reference::dfsph_reduce). Returns at once
// when the solve has converged (control.going = 0), so a solve recorded with spare
// iterations costs little after it stops.
#import common
#import dfsph

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> sorted: array<Particle>;
@group(0) @binding(5) var<uniform> dfsph: DfsphParams;
@group(0) @binding(6) var<storage, read> pair_scale: array<f32>;
@group(0) @binding(7) var<storage, read> pair_ref: array<u32>;
@group(0) @binding(8) var<storage, read> pair_count: array<u32>;
@group(0) @binding(9) var<storage, read_write> control: Control;
@group(0) @binding(10) var<storage, read> factor: array<f32>;
@group(0) @binding(11) var<storage, read_write> pos_delta: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> partials: array<f32>;

var<workgroup> wg_going: u32;

fn density_rate(i: u32, n: u32) -> f32 {
    let vi = sorted[i].vel;
    let xi = pos_delta[i].xyz;
    let m = mirrors_of(params, xi);
    var rate = 0.0;
    for (var k = 0u; k < pair_count[i]; k++) {
        let s = pair_slot(dfsph, n, i, k);
        let w = pair_ref[s];
        let j = w & PAIR_SLOT_MASK;
        let vj = pair_image(pair_mirror_bits(w), sorted[j].vel);
        rate += dot(vi - vj, pair_scale[s] * pair_offset(m, xi, w, pos_delta[j].xyz));
    }
    return rate;
}

fn rate(inv: Invocation, solve: u32) {
    if inv.lid == 0u {
        wg_going = control.going;
    }
    if workgroupUniformLoad(&wg_going) == 0u {
        return;
    }
    let i = invocation_index(inv);
    let n = params.num_particles;
    var share = 0.0;
    if i < n {
        let r = density_rate(i, n);
        let dt = control.dt;
        var value = 0.0;
        if solve == SOLVE_DIVERGENCE {
            if pair_count[i] >= dfsph.min_neighbours {
                let e = max(r, 0.0);
                value = dt * e * factor[i];
                share = dt * e / params.rest_density;
            }
        } else {
            let e = max(sorted[i].density + dt * r - params.rest_density, 0.0);
            value = e * factor[i];
            share = e / params.rest_density;
        }
        pos_delta[i].w = value;
    }
    let total = fold_sum(inv.lid, share);
    let w = workgroup_number(inv.wg, inv.nwg);
    if inv.lid == 0u && w < dfsph.num_partials {
        partials[w] = total;
    }
}

@compute @workgroup_size(WG)
fn rate_divergence(inv: Invocation) {
    rate(inv, SOLVE_DIVERGENCE);
}

@compute @workgroup_size(WG)
fn rate_density(inv: Invocation) {
    rate(inv, SOLVE_DENSITY);
}
