// DFSPH: the step's one neighbour search (reference::dfsph_pairs). Per sorted particle: its
// density (self, neighbours and, with wall_correction, the mirror ghosts), its real neighbour
// count, and its pairs closer than h, in the CPU's search order, into the pair slots
// (pair_slot; at most `capacity`, the true count raising control.max_pairs): the neighbour and
// its mirror (pair_ref) and the scalar s of m grad W_ij = s (x_i - x_j) (pair_scale), which
// the passes multiply by pair_offset.
#import common
#import kernels
#import neighbours
#import dfsph

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted: array<Particle>;
@group(0) @binding(4) var<storage, read_write> neighbours: array<u32>;
@group(0) @binding(5) var<uniform> dfsph: DfsphParams;
@group(0) @binding(6) var<storage, read_write> pair_scale: array<f32>;
@group(0) @binding(7) var<storage, read_write> pair_ref: array<u32>;
@group(0) @binding(8) var<storage, read_write> pair_count: array<u32>;
@group(0) @binding(9) var<storage, read_write> control: Control;
@group(0) @binding(11) var<storage, read_write> pos_delta: array<vec4<f32>>;

struct Found {
    sum: f32,
    real: u32,
    pairs: u32,
}

// One candidate at r = x_i - x_j (x_j the ghost's position for a ghost).
fn add(f: ptr<function, Found>, i: u32, r: vec3<f32>, j: u32, mirror: u32) {
    let r2 = dot(r, r);
    if r2 < params.h2 {
        (*f).sum += density_kernel(params, r2);
        (*f).real += select(0u, 1u, mirror == 0u);
        if r2 > 0.0 {
            let len = sqrt(r2);
            let k = (*f).pairs;
            if k < dfsph.capacity {
                let s = pair_slot(dfsph, params.num_particles, i, k);
                pair_scale[s] = -(params.mass * gradient_factor(params, len));
                pair_ref[s] = j | (mirror << PAIR_MIRROR_SHIFT);
            }
            (*f).pairs = k + 1u;
        }
    }
}

// The candidates around `y`'s cell, seen from x_i through mirror `mi` (identity when real).
fn search(f: ptr<function, Found>, i: u32, xi: vec3<f32>, y: vec3<f32>, mi: Mirror, mirror: u32) {
    let b = rows_around(params, y);
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = segment_slots(params, b, seg);
        for (var j = slots.x; j < slots.y; j++) {
            let xj = sorted[j].pos;
            if mirror == 0u {
                add(f, i, xi - xj, j, 0u);
            } else {
                add(f, i, xi - mirror_position(mi, xj), j, mirror);
            }
        }
    }
}

@compute @workgroup_size(WG)
fn dfsph_pairs(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let xi = sorted[i].pos;
    var f = Found(0.0, 0u, 0u);
    let identity = Mirror(vec3<f32>(1.0), vec3<f32>(0.0));
    search(&f, i, xi, xi, identity, 0u);
    if params.wall_correction != 0u {
        let m = mirrors_of(params, xi);
        for (var a = 0u; a < m.count.x; a++) {
            for (var b = 0u; b < m.count.y; b++) {
                for (var d = 0u; d < m.count.z; d++) {
                    if a == 0u && b == 0u && d == 0u {
                        continue;
                    }
                    let mi = mirror_at(m, a, b, d);
                    search(&f, i, xi, mirror_position(mi, xi), mi, a + 3u * b + 9u * d);
                }
            }
        }
    }
    sorted[i].density = params.mass * f.sum;
    // The position again beside delta, for the passes that read both of a neighbour (the
    // delta is the last solve's, which the next warm start reads).
    pos_delta[i] = vec4<f32>(xi, pos_delta[i].w);
    // The particle itself is among its candidates; a NaN position finds nobody.
    neighbours[i] = select(0u, f.real - 1u, f.real > 0u);
    pair_count[i] = min(f.pairs, dfsph.capacity);
    atomicMax(&control.max_pairs, f.pairs);
}
