// Shared by the DFSPH passes (dfsph_*.wgsl): their parameter block, the control block that
// carries a solve's progress from pass to pass on the device, and the layout of the step's
// neighbour pairs. CPU twins: sph_core::reference::dfsph* (same expressions, same order).
#import common

// sph_wgpu::dfsph::SOLVE_* : which solve a pass serves.
const SOLVE_DIVERGENCE: u32 = 0u;
const SOLVE_DENSITY: u32 = 1u;

// Matches `sph_wgpu::GpuDfsphParams` (a layout test checks it).
struct DfsphParams {
    // Pair slots per particle: pair k of particle i is at k * num_particles + i.
    capacity: u32,
    // Workgroups of a particle pass (the partials the checks gather).
    num_partials: u32,
    // The divergence solve's surface threshold (neighbours, ghosts included).
    min_neighbours: u32,
    // 1 when the divergence solve runs (it then starts each step's pressure sum).
    divergence: u32,
    min_iterations: u32,
    max_iterations: u32,
    divergence_tolerance: f32,
    density_tolerance: f32,
    divergence_warm_start: f32,
    density_warm_start: f32,
    cfl: f32,
    // dfsph.dt_max capped by the viscous and force limits [s].
    dt_cap: f32,
    dt_min: f32,
    // The rest of the frame for the next step [s], or 0 for none (reference::frame_dt).
    remaining: f32,
    // dfsph_factor's floor of the denominator.
    tiny: f32,
    // 1 for the first evaluation: the CFL step from |v + g dt_cap| (DfsphSolver::new).
    start: u32,
}

// Matches `sph_wgpu::GpuDfsphControl`: written by dfsph_check (one invocation) and read by
// every pass, so that a converged solve's remaining dispatches return at once.
struct Control {
    // The step's dt [s] (before the CFL pass of a step: the last step's).
    dt: f32,
    // The fastest |v + a dt_prev| the CFL pass found [m/s].
    v_max: f32,
    // The CFL step before the frame's cut [s].
    cfl_dt: f32,
    // 1 while the current solve iterates ("active" is reserved in WGSL).
    going: u32,
    // Iterations of the current solve, and the mean error it reached.
    iterations: u32,
    error: f32,
    divergence_iterations: u32,
    divergence_error: f32,
    density_iterations: u32,
    density_error: f32,
    // 1 when the CFL step fell below dt_min or is NaN.
    diverged: u32,
    // The most pairs any particle had at the last search (more than `capacity`: lost).
    max_pairs: atomic<u32>,
}

fn pair_slot(d: DfsphParams, n: u32, i: u32, k: u32) -> u32 {
    return k * n + i;
}

// A pair's neighbour slot and its ghost's mirror share a word: the slot in the low 27 bits,
// above them the mirror's options a + 3 b + 9 d (mirror_at's, 0 for a real neighbour).
const PAIR_SLOT_MASK: u32 = 0x07ffffffu;
const PAIR_MIRROR_SHIFT: u32 = 27u;

// The mirror bits of a pair word's ghost: bit a set where axis a is mirrored (reference
// Pair::mirror).
fn pair_mirror_bits(word: u32) -> u32 {
    let code = word >> PAIR_MIRROR_SHIFT;
    return select(0u, 1u, code % 3u != 0u) | select(0u, 2u, (code / 3u) % 3u != 0u)
        | select(0u, 4u, code / 9u != 0u);
}

// x_i - x_j of the pair of a particle at xi (with mirrors m: mirrors_of(params, xi)) stored as
// `word`, x_j the ghost's position for a ghost: the search's own expression on the same
// positions (they do not move between the search and the drift), so the m grad W_ij that a
// pass rebuilds as pair_scale * offset is, to the bit, the one the search found. The pairs
// keep 8 bytes a slot instead of 20: the solves sweep them every iteration and a GPU's
// bandwidth is what they cost.
fn pair_offset(m: Mirrors, xi: vec3<f32>, word: u32, xj: vec3<f32>) -> vec3<f32> {
    let code = word >> PAIR_MIRROR_SHIFT;
    if code == 0u {
        return xi - xj;
    }
    return xi - mirror_position(mirror_at(m, code % 3u, (code / 3u) % 3u, code / 9u), xj);
}

// Pair::image: the free-slip image of a ghost's velocity (mirrored components reversed).
fn pair_image(mirror: u32, v: vec3<f32>) -> vec3<f32> {
    if mirror == 0u {
        return v;
    }
    let flip = vec3<f32>(
        select(1.0, -1.0, (mirror & 1u) != 0u),
        select(1.0, -1.0, (mirror & 2u) != 0u),
        select(1.0, -1.0, (mirror & 4u) != 0u),
    );
    return v * flip;
}

// Pair::friction_image: the velocity the viscosity sees of a neighbour.
fn pair_friction_image(p: Params, mirror: u32, v: vec3<f32>) -> vec3<f32> {
    if mirror == 0u {
        return v;
    }
    if p.no_slip != 0u {
        return -v;
    }
    return pair_image(mirror, v);
}

// The pairwise fold of one workgroup's values (reference::dfsph_reduce::fold_block): stride
// WG/2, WG/4, ..., 1. Every invocation of the workgroup must call it (it has barriers).
var<workgroup> fold_tile: array<f32, WG>;

fn fold_sum(lid: u32, x: f32) -> f32 {
    fold_tile[lid] = x;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s >> 1u) {
        if lid < s {
            fold_tile[lid] += fold_tile[lid + s];
        }
        workgroupBarrier();
    }
    let total = fold_tile[0];
    workgroupBarrier();
    return total;
}

// The same fold with max (order does not matter for max, but the shape is shared).
fn fold_max(lid: u32, x: f32) -> f32 {
    fold_tile[lid] = x;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s >> 1u) {
        if lid < s {
            fold_tile[lid] = max(fold_tile[lid], fold_tile[lid + s]);
        }
        workgroupBarrier();
    }
    let total = fold_tile[0];
    workgroupBarrier();
    return total;
}
