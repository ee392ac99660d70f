// The obstacles' twin of the box walls (reference::boundary::keep_out): a fluid particle near
// a boundary (`near`, from the last boundary_density) that the step carried into an obstacle,
// or out of a container, is put back out on the surface and its velocity into the body,
// relative to the body's, reversed and scaled by the restitution. The CPU asks parry3d for the
// closest point (its BVH); here each body's triangles are searched in turn for the closest
// point, and its feature's angle-weighted pseudo-normal (of the face, an edge or a corner,
// computed on the host as parry does) decides inside, which is exact for the closed,
// consistently oriented meshes the scene check lets through. Rays along the axes for the exit
// past a box wall are cast against the same triangles. Counts the particles it moved.
#import common
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> particles: array<Particle>;
@group(0) @binding(4) var<storage, read> near: array<u32>;
@group(0) @binding(8) var<storage, read> triangles: array<Triangle>;
@group(0) @binding(9) var<storage, read_write> kept: array<atomic<u32>>;

// Matches `sph_wgpu::layout::GpuTriangle`.
struct Triangle {
    corner: array<vec4<f32>, 3>,
    face: vec4<f32>,
    edge: array<vec4<f32>, 3>,
    vertex: array<vec4<f32>, 3>,
}

// Feature codes of a closest point on a triangle.
const FACE: u32 = 0u;
const EDGE_AB: u32 = 1u;
const EDGE_BC: u32 = 2u;
const EDGE_CA: u32 = 3u;
const CORNER_A: u32 = 4u;
const CORNER_B: u32 = 5u;
const CORNER_C: u32 = 6u;

struct OnTriangle {
    point: vec3<f32>,
    feature: u32,
}

// The closest point of triangle abc to p, and its feature (Ericson, Real-Time Collision
// Detection, 5.1.5).
fn closest_on_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> OnTriangle {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return OnTriangle(a, CORNER_A);
    }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return OnTriangle(b, CORNER_B);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return OnTriangle(a + ab * (d1 / (d1 - d3)), EDGE_AB);
    }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return OnTriangle(c, CORNER_C);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return OnTriangle(a + ac * (d2 / (d2 - d6)), EDGE_CA);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return OnTriangle(b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), EDGE_BC);
    }
    let denom = 1.0 / (va + vb + vc);
    return OnTriangle(a + ab * (vb * denom) + ac * (vc * denom), FACE);
}

fn pseudo_normal(t: Triangle, feature: u32) -> vec3<f32> {
    switch feature {
        case 1u, 2u, 3u: {
            return t.edge[feature - 1u].xyz;
        }
        case 4u, 5u, 6u: {
            return t.vertex[feature - 4u].xyz;
        }
        default: {
            return t.face.xyz;
        }
    }
}

// MeshQuery::closest: the closest surface point of the body (in its frame at t = 0), its
// distance, and whether p is inside.
struct Closest {
    point: vec3<f32>,
    distance: f32,
    inside: bool,
}

fn closest_on_body(body: Body, p: vec3<f32>) -> Closest {
    var best = Closest(p, 3.4e38, false);
    var best2 = 3.4e38;
    let first = body.triangles.x;
    for (var t = first; t < first + body.triangles.y; t++) {
        let tri = triangles[t];
        let on = closest_on_triangle(p, tri.corner[0].xyz, tri.corner[1].xyz, tri.corner[2].xyz);
        let d = p - on.point;
        let d2 = dot(d, d);
        if d2 < best2 {
            best2 = d2;
            best = Closest(on.point, 0.0, dot(d, pseudo_normal(tri, on.feature)) < 0.0);
        }
    }
    best.distance = length(best.point - p);
    return best;
}

// MeshQuery::ray_distance: the first hit along the unit direction dir from origin within max
// (Moller-Trumbore over the body's triangles, both sides), or -1 for none.
fn ray_distance(body: Body, origin: vec3<f32>, dir: vec3<f32>, max_t: f32) -> f32 {
    var best = -1.0;
    let first = body.triangles.x;
    for (var t = first; t < first + body.triangles.y; t++) {
        let tri = triangles[t];
        let a = tri.corner[0].xyz;
        let e1 = tri.corner[1].xyz - a;
        let e2 = tri.corner[2].xyz - a;
        let pv = cross(dir, e2);
        let det = dot(e1, pv);
        if abs(det) < 1e-12 {
            continue;
        }
        let inv_det = 1.0 / det;
        let tv = origin - a;
        let u = dot(tv, pv) * inv_det;
        if u < 0.0 || u > 1.0 {
            continue;
        }
        let qv = cross(tv, e1);
        let v = dot(dir, qv) * inv_det;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        let hit = dot(e2, qv) * inv_det;
        if hit >= 0.0 && hit <= max_t && (best < 0.0 || hit < best) {
            best = hit;
        }
    }
    return best;
}

fn in_box(x: vec3<f32>) -> bool {
    return all(x >= params.box_min) && all(x <= params.box_max);
}

// The way out of a body: off the surface by the overshoot times the restitution (at most h/2).
fn exit_offset(depth: f32) -> f32 {
    return min(depth * params.restitution, 0.5 * params.h);
}

struct Exit {
    point: vec3<f32>,
    normal: vec3<f32>,
    to: vec3<f32>,
}

// reference::boundary's exit: the surface point, the outward normal for the fluid there and
// the place the particle is put, in the scene's frame; past a box wall (a body standing on
// the floor), the nearest exit along the six axes that stays in the box; where none does,
// the place clamped into the box.
fn exit_of(body: Body, p: vec3<f32>, cl: Closest) -> Exit {
    let n = body_rotate(body, (cl.point - p) / cl.distance);
    let point = body_apply(body, cl.point);
    let to = point + n * exit_offset(cl.distance);
    if in_box(to) {
        return Exit(point, n, to);
    }
    var best = Exit(point, n, clamp(to, params.box_min, params.box_max));
    var best_d = -1.0;
    for (var k = 0u; k < 6u; k++) {
        var axis = vec3<f32>(0.0);
        axis[k / 2u] = select(1.0, -1.0, k % 2u == 1u);
        let dir = body_unrotate(body, axis);
        let d = ray_distance(body, p, dir, body.hi.w);
        if d < 0.0 {
            continue;
        }
        let at = body_apply(body, p + dir * d);
        let out = at + axis * exit_offset(d);
        if in_box(out) && (best_d < 0.0 || d < best_d) {
            best_d = d;
            best = Exit(at, axis, out);
        }
    }
    return best;
}

@compute @workgroup_size(WG)
fn keep_out(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles || near[i] == 0u {
        return;
    }
    var x = particles[i].pos;
    var v = particles[i].vel;
    var moved = false;
    for (var k = 0u; k < bparams.bodies; k++) {
        let body = bparams.body[k];
        let p = body_invert(body, x);
        let container = body.lo.w != 0.0;
        if !container && (any(p < body.lo.xyz) || any(p > body.hi.xyz)) {
            continue;
        }
        let cl = closest_on_body(body, p);
        if cl.inside == container || cl.distance == 0.0 {
            continue;
        }
        let e = exit_of(body, p, cl);
        x = e.to;
        // The velocity relative to the body's surface there is reflected.
        let vb = body_velocity(body, e.point);
        let vn = dot(v - vb, e.normal);
        if vn < 0.0 {
            v -= e.normal * (vn * (1.0 + params.restitution));
        }
        moved = true;
    }
    if moved {
        particles[i].pos = x;
        particles[i].vel = v;
        atomicAdd(&kept[0], 1u);
    }
}
