// DFSPH: the warm start of a solve (DfsphSolver::solve): a particle compressed now
// (delta_i > 0 from the rate pass just before) takes the given fraction of the last step's
// sum kappa as its delta, which the warm kick applies; `applied` keeps it for the step's
// pressure sum, and kappa restarts at 0. Without a warm start, `clear_*` only restarts
// kappa and `applied`.
#import common
#import dfsph

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted: array<Particle>;
@group(0) @binding(5) var<uniform> dfsph: DfsphParams;
@group(0) @binding(11) var<storage, read_write> pos_delta: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> applied: array<f32>;

fn kappa(i: u32, solve: u32) -> f32 {
    if solve == SOLVE_DENSITY {
        return sorted[i].acc.x;
    }
    return sorted[i].acc.y;
}

fn set_kappa(i: u32, solve: u32, value: f32) {
    if solve == SOLVE_DENSITY {
        sorted[i].acc.x = value;
    } else {
        sorted[i].acc.y = value;
    }
}

fn warm(inv: Invocation, solve: u32, fraction: f32) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    var d = 0.0;
    if pos_delta[i].w > 0.0 {
        d = kappa(i, solve) * fraction;
    }
    pos_delta[i].w = d;
    applied[i] = d;
    set_kappa(i, solve, 0.0);
}

fn clear(inv: Invocation, solve: u32) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    applied[i] = 0.0;
    set_kappa(i, solve, 0.0);
}

@compute @workgroup_size(WG)
fn warm_divergence(inv: Invocation) {
    warm(inv, SOLVE_DIVERGENCE, dfsph.divergence_warm_start);
}

@compute @workgroup_size(WG)
fn warm_density(inv: Invocation) {
    warm(inv, SOLVE_DENSITY, dfsph.density_warm_start);
}

@compute @workgroup_size(WG)
fn clear_divergence(inv: Invocation) {
    clear(inv, SOLVE_DIVERGENCE);
}

@compute @workgroup_size(WG)
fn clear_density(inv: Invocation) {
    clear(inv, SOLVE_DENSITY);
}
