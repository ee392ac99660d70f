// DFSPH: one pressure iteration's velocity update dv_i = -(1/dt) sum m (delta_i + delta_j)
// grad W_ij over the step's pairs (reference::dfsph_kick; a ghost carries its particle's
// delta), in place: each invocation writes only its own velocity. The iterations' kicks also
// add delta_i to the solve's sum kappa (acc.x for the density solve, acc.y for the
// divergence solve), the warm start's does not. Returns at once after the solve converged.
#import common
#import dfsph

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted: array<Particle>;
@group(0) @binding(5) var<uniform> dfsph: DfsphParams;
@group(0) @binding(6) var<storage, read> pair_scale: array<f32>;
@group(0) @binding(7) var<storage, read> pair_ref: array<u32>;
@group(0) @binding(8) var<storage, read> pair_count: array<u32>;
@group(0) @binding(9) var<storage, read_write> control: Control;
@group(0) @binding(11) var<storage, read> pos_delta: array<vec4<f32>>;

// 0: the warm start's kick; 1: the density solve's; 2: the divergence solve's.
fn kick(inv: Invocation, sum_into: u32) {
    let i = invocation_index(inv);
    let n = params.num_particles;
    if i >= n || control.going == 0u {
        return;
    }
    let me = pos_delta[i];
    let di = me.w;
    let xi = me.xyz;
    let m = mirrors_of(params, xi);
    var sum = vec3<f32>(0.0);
    for (var k = 0u; k < pair_count[i]; k++) {
        let s = pair_slot(dfsph, n, i, k);
        let w = pair_ref[s];
        // One 16-byte read of the neighbour: its position and its delta.
        let o = pos_delta[w & PAIR_SLOT_MASK];
        let grad = pair_scale[s] * pair_offset(m, xi, w, o.xyz);
        sum += grad * (di + o.w);
    }
    let scale = -1.0 / control.dt;
    sorted[i].vel = sorted[i].vel + sum * scale;
    if sum_into == 1u {
        sorted[i].acc.x += di;
    } else if sum_into == 2u {
        sorted[i].acc.y += di;
    }
}

@compute @workgroup_size(WG)
fn kick_warm(inv: Invocation) {
    kick(inv, 0u);
}

@compute @workgroup_size(WG)
fn kick_density(inv: Invocation) {
    kick(inv, 1u);
}

@compute @workgroup_size(WG)
fn kick_divergence(inv: Invocation) {
    kick(inv, 2u);
}
