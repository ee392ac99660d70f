// Shared by every pass: the parameter block, the particle layout, the invocation index, the
// grid hash, the equation of state and the wall mirrors (the kernels are in kernels.wgsl). The
// CPU twins are in sph-core's `reference` (`constants`, `walls`) and `grid`; keep the
// expressions in the same order as there, so the GPU rounds as the CPU does.

// sph_wgpu::pipelines::WORKGROUP (checked by tests/layout.rs).
const WG: u32 = 256u;

// sph_wgpu::layout::FORMULATION_* (checked by tests/layout.rs).
const FORMULATION_CONSISTENT: u32 = 0u;
const FORMULATION_CLASSIC: u32 = 1u;

// Matches `sph_wgpu::GpuParams`, which encase lays out as WGSL does (a layout test checks the
// bytes it writes at each member's offset).
struct Params {
    box_min: vec3<f32>,
    h: f32,
    box_max: vec3<f32>,
    h2: f32,
    gravity: vec3<f32>,
    mass: f32,
    grid_origin: vec3<f32>,
    cell: f32,
    grid_dims: vec3<u32>,
    num_cells: u32,
    num_particles: u32,
    formulation: u32,
    clamp_pressure: u32,
    wall_correction: u32,
    rest_density: f32,
    stiffness: f32,
    restitution: f32,
    dt: f32,
    density_coef: f32,
    gradient_coef: f32,
    viscosity_coef: f32,
    half_dt: f32,
    spacing: f32,
    no_slip: u32,
    // k/kappa, the stiffness of the elastic energy (diagnostics only).
    energy_stiffness: f32,
    // Bucket blocks of the grid (sph_core::grid::Grid::columns): dims.x·dims.y when dense.
    grid_columns: u32,
    // Cells along z in a block (Grid::slab): dims.z when dense.
    grid_slab: u32,
}

// Matches `sph_wgpu::GpuParticle`; position first so a renderer can read it as a vertex attribute.
struct Particle {
    pos: vec3<f32>,
    id: u32,
    // v^{n-1/2}
    vel: vec3<f32>,
    density: f32,
    acc: vec3<f32>,
    pressure: f32,
}

// The sorted copy that reorder gathers and the neighbour loops read (issue 15): two arrays of
// vec4<f32> instead of Particles, so a candidate's position and density are one 16-byte read
// and its velocity another, where a 48-byte Particle spread them over three sectors.
//   sorted_pos[k] = (x, density): reorder copies the state's density, the density pass (and
//                   boundary_density) write it;
//   sorted_vel[k] = (v^{n-1/2}, the id's bits): forces writes the id back into the state.
// The pressure is not stored: every reader takes pressure_of(density), which is what the
// density passes stored (the same function of the same value, so the same bits); stored, it
// took the lane the id needs, and boundary_density would bind a fifth storage buffer. The
// acceleration is not carried: forces computes it. DFSPH, whose passes keep their state in
// acc, works on a whole-Particle copy (reorder_whole).
fn sorted_vel_of(q: Particle) -> vec4<f32> {
    // The id rides as raw bits: only loaded, stored and bitcast back, never in arithmetic, and
    // every backend moves a storage word untouched (SPIR-V OpLoad/OpStore, HLSL's
    // ByteAddressBuffer Load/Store of asuint/asfloat, MSL device loads), denormal or not.
    return vec4<f32>(q.vel, bitcast<f32>(q.id));
}

fn sorted_id(vel: vec4<f32>) -> u32 {
    return bitcast<u32>(vel.w);
}

// The global index of an invocation. Dispatches wider than the per-dimension workgroup limit
// are split over y, so the workgroup's linear number spans x and y.
fn global_index(wg: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wg.y * nwg.x + wg.x) * WG + lid;
}

// The builtins an entry point over particles or cells takes, as one parameter.
struct Invocation {
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
}

fn invocation_index(inv: Invocation) -> u32 {
    return global_index(inv.wg, inv.nwg, inv.lid);
}

fn workgroup_number(wg: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wg.y * nwg.x + wg.x;
}

// True for ±inf and NaN. A bit test, because comparisons with NaN may be folded away by a
// driver that assumes finite math.
fn non_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u;
}

fn non_finite3(v: vec3<f32>) -> bool {
    return non_finite(v.x) || non_finite(v.y) || non_finite(v.z);
}

// Grid::cell_of: positions outside the grid fall into its border cells; NaN goes to 0.
fn cell_of(p: Params, x: vec3<f32>) -> vec3<u32> {
    let c = floor((x - p.grid_origin) / p.cell);
    let top = vec3<f32>(p.grid_dims - vec3<u32>(1u));
    let lo = select(vec3<f32>(0.0), c, c > vec3<f32>(0.0));
    let cl = select(top, lo, lo < top);
    return vec3<u32>(cl);
}

// Grid::hash: the bucket z mod slab + slab block(x, y, z / slab), on a dense grid (one slab
// of dimZ cells) the original program's z + y dimZ + x dimY dimZ.
fn cell_hash(p: Params, c: vec3<u32>) -> u32 {
    return c.z % p.grid_slab + p.grid_slab * grid_block(p, c.x, c.y, c.z / p.grid_slab);
}

// Grid::is_hashed: blocks share buckets.
fn grid_is_hashed(p: Params) -> bool {
    return p.grid_slab != p.grid_dims.z || p.grid_columns != p.grid_dims.x * p.grid_dims.y;
}

// Grid::block: the bucket block of column (x, y)'s slab s: the original column y + x dimY
// when dense, else the block's original index y + x dimY + s dimX dimY modulo the (odd)
// number of bucket blocks.
fn grid_block(p: Params, x: u32, y: u32, s: u32) -> u32 {
    let column = y + x * p.grid_dims.y;
    if !grid_is_hashed(p) {
        return column;
    }
    return (column + s * (p.grid_dims.x * p.grid_dims.y)) % p.grid_columns;
}

// Constants::pressure: the equation of state.
fn pressure_of(p: Params, density: f32) -> f32 {
    let pr = p.stiffness * (density - p.rest_density);
    if p.clamp_pressure != 0u {
        return max(pr, 0.0);
    }
    return pr;
}

// The mirrors of for_each_mirror: per axis, option 0 is the identity, options 1 and 2 reflect
// across the walls nearer than h (lower wall first), at offsets off1 and off2.
struct Mirrors {
    count: vec3<u32>,
    off1: vec3<f32>,
    off2: vec3<f32>,
}

fn mirrors_of(p: Params, x: vec3<f32>) -> Mirrors {
    var m = Mirrors(vec3<u32>(1u), vec3<f32>(0.0), vec3<f32>(0.0));
    for (var axis = 0u; axis < 3u; axis++) {
        let lo = p.box_min[axis];
        let hi = p.box_max[axis];
        if x[axis] - lo < p.h {
            m.off1[axis] = 2.0 * lo;
            m.count[axis] = 2u;
        }
        if hi - x[axis] < p.h {
            if m.count[axis] == 1u {
                m.off1[axis] = 2.0 * hi;
            } else {
                m.off2[axis] = 2.0 * hi;
            }
            m.count[axis] += 1u;
        }
    }
    return m;
}

fn mirror_sign(a: u32) -> f32 {
    return select(-1.0, 1.0, a == 0u);
}

fn mirror_offset(a: u32, o1: f32, o2: f32) -> f32 {
    if a == 0u {
        return 0.0;
    }
    return select(o2, o1, a == 1u);
}

struct Mirror {
    sign: vec3<f32>,
    offset: vec3<f32>,
}

// Mirror (a, b, d) of the set, a/b/d the option per axis.
fn mirror_at(m: Mirrors, a: u32, b: u32, d: u32) -> Mirror {
    let sign = vec3<f32>(mirror_sign(a), mirror_sign(b), mirror_sign(d));
    let offset = vec3<f32>(
        mirror_offset(a, m.off1.x, m.off2.x),
        mirror_offset(b, m.off1.y, m.off2.y),
        mirror_offset(d, m.off1.z, m.off2.z),
    );
    return Mirror(sign, offset);
}

fn mirror_position(m: Mirror, x: vec3<f32>) -> vec3<f32> {
    return m.sign * x + m.offset;
}

// Mirror::velocity: a no-slip wall's ghost moves opposite to the fluid; a free-slip wall's
// ghost has only its normal components reversed.
fn ghost_velocity(p: Params, m: Mirror, v: vec3<f32>) -> vec3<f32> {
    if p.no_slip != 0u {
        return -v;
    }
    return m.sign * v;
}

struct PosVel {
    x: vec3<f32>,
    v: vec3<f32>,
}

// The walls of integrate_one after a drift to x at velocity v: a particle past a wall is
// reflected back in (restitution e) and its normal velocity reversed and damped.
fn walls(p: Params, x_in: vec3<f32>, v_in: vec3<f32>) -> PosVel {
    var x = x_in;
    var v = v_in;
    let e = p.restitution;
    for (var axis = 0u; axis < 3u; axis++) {
        let lo = p.box_min[axis];
        let hi = p.box_max[axis];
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
    return PosVel(x, v);
}
