// The guards of VALIDATION.md and the whole-fluid measures of sph_core::diagnostics as a
// reduction: `partials` folds each workgroup's particles into one record, `finish` folds the
// records in a fixed order (one workgroup), so the result is the same on every run.
// Velocities are v^n = v^{n-1/2} + a^n dt/2, as in the CPU snapshot.
#import common

// Matches `sph_wgpu::GpuDiagnostics`.
struct Diag {
    kinetic: f32,
    potential: f32,
    internal: f32,
    momentum_scale: f32,
    momentum: vec3<f32>,
    v_max: f32,
    angular: vec3<f32>,
    density_min: f32,
    density_max: f32,
    density_sum: f32,
    outside_box: u32,
    on_wall: u32,
    non_finite: u32,
    out_of_grid: u32,
    finite: u32,
    bad_id: u32,
}

struct DiagParams {
    len: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> particles: array<Particle>;
@group(0) @binding(2) var<storage, read_write> out: array<Diag>;

// Half the usual workgroup, two particles per invocation: a tile of WG records would pass the
// 16 KiB of workgroup memory that every adapter offers.
const DIAG_WG: u32 = 128u;
const BIG: f32 = 3.40282347e38;

var<workgroup> tile: array<Diag, DIAG_WG>;

fn empty() -> Diag {
    return Diag(0.0, 0.0, 0.0, 0.0, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), BIG, -BIG, 0.0, 0u, 0u, 0u, 0u, 0u, 0u);
}

fn combine(a: Diag, b: Diag) -> Diag {
    return Diag(
        a.kinetic + b.kinetic,
        a.potential + b.potential,
        a.internal + b.internal,
        a.momentum_scale + b.momentum_scale,
        a.momentum + b.momentum,
        max(a.v_max, b.v_max),
        a.angular + b.angular,
        min(a.density_min, b.density_min),
        max(a.density_max, b.density_max),
        a.density_sum + b.density_sum,
        a.outside_box + b.outside_box,
        a.on_wall + b.on_wall,
        a.non_finite + b.non_finite,
        a.out_of_grid + b.out_of_grid,
        a.finite + b.finite,
        a.bad_id + b.bad_id,
    );
}

// ln(x) + 1/x - 1 with x = rho/rho0, which cancels to about y^2/2 in f32 near rest: written as
// -ln(1 - y) - y = y^2/2 + y^3/3 + ..., y = (rho - rho0)/rho, summed as a series when small.
fn elastic(rho: f32, rho0: f32) -> f32 {
    let y = (rho - rho0) / rho;
    if abs(y) > 0.1 {
        return -log(1.0 - y) - y;
    }
    var term = y * y;
    var sum = 0.0;
    for (var k = 2.0; k <= 12.0; k += 1.0) {
        sum += term / k;
        term *= y;
    }
    return sum;
}

fn measure(q: Particle) -> Diag {
    var d = empty();
    let x = q.pos;
    let v = q.vel + q.acc * params.half_dt;
    let rho = q.density;
    if q.id >= params.num_particles {
        d.bad_id = 1u;
    }
    let c = floor((x - params.grid_origin) / params.cell);
    // Written so that a NaN (every comparison false) counts as outside.
    if !(all(c >= vec3<f32>(0.0)) && all(c < vec3<f32>(params.grid_dims))) {
        d.out_of_grid = 1u;
    }
    if non_finite3(x) || non_finite3(v) || non_finite(rho) {
        d.non_finite = 1u;
        return d;
    }
    let m = params.mass;
    d.finite = 1u;
    d.kinetic = 0.5 * m * dot(v, v);
    d.potential = -m * dot(params.gravity, x);
    let rho0 = params.rest_density;
    if rho > 0.0 && (params.clamp_pressure == 0u || rho > rho0) {
        d.internal = m * params.energy_stiffness * elastic(rho, rho0);
    }
    d.momentum = m * v;
    d.momentum_scale = m * length(v);
    d.angular = m * cross(x, v);
    d.v_max = length(v);
    d.density_min = rho;
    d.density_max = rho;
    d.density_sum = rho;
    let eps = 1e-6 * params.spacing;
    if any(x < params.box_min - eps) || any(x > params.box_max + eps) {
        d.outside_box = 1u;
    }
    let wall = 0.1 * params.spacing;
    let near = min(x - params.box_min, params.box_max - x);
    if min(near.x, min(near.y, near.z)) < wall {
        d.on_wall = 1u;
    }
    return d;
}

fn reduce_tile(lid: u32) {
    for (var s = DIAG_WG / 2u; s > 0u; s = s >> 1u) {
        if lid < s {
            tile[lid] = combine(tile[lid], tile[lid + s]);
        }
        workgroupBarrier();
    }
}

@compute @workgroup_size(DIAG_WG)
fn partials(inv: Invocation) {
    let block = workgroup_number(inv.wg, inv.nwg);
    let lid = inv.lid;
    let i = block * WG + lid;
    var d = empty();
    if i < params.num_particles {
        d = measure(particles[i]);
    }
    if i + DIAG_WG < params.num_particles {
        d = combine(d, measure(particles[i + DIAG_WG]));
    }
    tile[lid] = d;
    workgroupBarrier();
    reduce_tile(lid);
    if lid == 0u && block * WG < params.num_particles {
        out[block] = tile[0];
    }
}

@group(0) @binding(3) var<uniform> finish_params: DiagParams;
@group(0) @binding(4) var<storage, read> records: array<Diag>;
@group(0) @binding(5) var<storage, read_write> total: Diag;

@compute @workgroup_size(DIAG_WG)
fn finish(@builtin(local_invocation_index) lid: u32) {
    var d = empty();
    for (var k = lid; k < finish_params.len; k += DIAG_WG) {
        d = combine(d, records[k]);
    }
    tile[lid] = d;
    workgroupBarrier();
    reduce_tile(lid);
    if lid == 0u {
        total = tile[0];
    }
}
