// Shared by the boundary stages of mesh obstacles (reference::boundary): the boundary
// particle's layout, the boundary's uniform block (counts, and each body's pose and velocity
// at the step's time), the boundary particles' own cell ranges over the fluid's grid, and
// their 27-cell visit in the CPU's order (grid::for_each_candidate over Boundary::index).
#import common
#import kernels
#import neighbours

// sph_wgpu::layout::MAX_GPU_BODIES (checked by tests/layout.rs).
const MAX_BODIES: u32 = 16u;

// Matches `sph_wgpu::layout::GpuBoundaryParticle`.
struct BoundaryParticle {
    pos: vec3<f32>,
    psi: f32,
    vel: vec3<f32>,
    static_density: f32,
    rest: vec3<f32>,
    density: f32,
    pressure_force: vec3<f32>,
    pressure: f32,
    friction_force: vec3<f32>,
    body: u32,
}

// Matches `sph_wgpu::layout::GpuBody`: x -> R x + T, v(x) = linear + omega x (x - center).
struct Body {
    rotation: array<vec4<f32>, 3>,
    translation: vec4<f32>,
    // w: 1 for a moving body.
    linear: vec4<f32>,
    omega: vec4<f32>,
    center: vec4<f32>,
    // w: 1 when the fluid is inside (a container).
    lo: vec4<f32>,
    // w: the length of the rest bounds' diagonal.
    hi: vec4<f32>,
    // first triangle, count
    triangles: vec4<u32>,
}

// Matches `sph_wgpu::layout::GpuBoundaryParams`.
struct BoundaryParams {
    count: u32,
    bodies: u32,
    time: f32,
    volume_scale: f32,
    body: array<Body, MAX_BODIES>,
}

@group(0) @binding(5) var<storage, read> boundary_cells: array<vec2<u32>>;
@group(0) @binding(7) var<uniform> bparams: BoundaryParams;

// The boundary particles' slots [start, end) of segment `seg` of the box (the fluid's grid,
// their own ranges).
fn boundary_segment_slots(p: Params, b: CellBox, seg: u32) -> vec2<u32> {
    let buckets = segment_buckets(p, b, seg);
    if buckets.z == 0u {
        return vec2<u32>(0u, 0u);
    }
    return vec2<u32>(boundary_cells[buckets.x].x, boundary_cells[buckets.y].y);
}

// Pose::apply in f32: R x + T, each row's sum in the order x, y, z, then T.
fn body_apply(b: Body, x: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(
        dot3(b.rotation[0].xyz, x),
        dot3(b.rotation[1].xyz, x),
        dot3(b.rotation[2].xyz, x),
    ) + b.translation.xyz;
}

// R v, for directions.
fn body_rotate(b: Body, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot3(b.rotation[0].xyz, v), dot3(b.rotation[1].xyz, v), dot3(b.rotation[2].xyz, v));
}

// R^T v, for directions.
fn body_unrotate(b: Body, v: vec3<f32>) -> vec3<f32> {
    return b.rotation[0].xyz * v.x + b.rotation[1].xyz * v.y + b.rotation[2].xyz * v.z;
}

// Pose::invert: R^T (x - T), where a point of space now was on the body at t = 0.
fn body_invert(b: Body, x: vec3<f32>) -> vec3<f32> {
    return body_unrotate(b, x - b.translation.xyz);
}

// Motion::velocity at x (zero for a static body).
fn body_velocity(b: Body, x: vec3<f32>) -> vec3<f32> {
    return b.linear.xyz + cross(b.omega.xyz, x - b.center.xyz);
}

fn dot3(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

// The two accelerations of reference::boundary's pair: of fluid particle i from boundary
// particle b at r = x_i - x_b (r^2 < h^2).
struct BoundaryPair {
    pressure: vec3<f32>,
    friction: vec3<f32>,
}

// reference::boundary::pair, in its order: the symmetric pressure term and, with no_slip, the
// fluid's viscosity with a neighbour of volume-mass psi moving at vb.
fn boundary_pair(p: Params, r: vec3<f32>, r2: f32, vi: vec3<f32>, rhoi: f32, pi: f32, psi: f32, vb: vec3<f32>, rhob: f32, pb: f32) -> BoundaryPair {
    let len = sqrt(r2);
    var out = BoundaryPair(vec3<f32>(0.0), vec3<f32>(0.0));
    if len > 0.0 {
        out.pressure = r * (psi * (pi / (rhoi * rhoi) + pb / (rhob * rhob)) * gradient_factor(p, len));
    }
    if p.no_slip != 0u {
        out.friction = (vb - vi) * (p.viscosity_coef / p.mass * psi * viscosity_factor(p, len, rhoi, p.rest_density));
    }
    return out;
}
