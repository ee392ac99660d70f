// Shared by the surface passes: their parameter block, the brick addressing and the grid
// conventions of sph-core's `surface` (the CPU reference), kept in the same expression order
// so the GPU rounds as the CPU does.
//
// The sampling grid is cut into bricks of BRICK^3 cells; brick b owns the points whose index
// divided by BRICK is b (the lowest corner of each of its cells). Only bricks near particles
// are active; their points are stored densely, slot by slot, in the order of the active list.
// A point in no active brick has field 0.
//
// The per-point arrays may pass one binding's size limit; the passes then run in windows:
// each window owns a run of slots (own_first, own_slots) and binds the per-point arrays from
// slot bound_first on for bound_slots slots: its own slots and every active brick next to them
// (brick index within ±(1 + bricks.x + bricks.x·bricks.y)), so a window reads its neighbours'
// values but writes only its own. One window binds everything when it fits. Emission may cut
// a window further, by the mesh's own arrays (vertex_offset, triangle_offset).

// sph-core `surface::bricks::{BRICK, BRICK_POINTS, NO_SLOT}`; tests/surface_layout.rs holds
// them (and WG) equal in every surface pass.
const BRICK: u32 = 8u;
const BRICK_POINTS: u32 = 512u;
const NONE: u32 = 0xffffffffu;

// Matches `sph_wgpu::surface::GpuSurfaceParams` (a layout test checks size and offsets).
struct SurfaceParams {
    // Point (0, 0, 0) [m] and the distance between points [m].
    origin: vec3<f32>,
    cell: f32,
    // Points per axis.
    dims: vec3<u32>,
    num_particles: u32,
    // Bricks per axis: ceil((dims - 1) / BRICK).
    bricks: vec3<u32>,
    // Words between two particles' positions in the particle buffer.
    stride: u32,
    // Influence radius R [m], 1 / cell, 1 / R, all computed on the CPU as sph-core does.
    radius: f32,
    inv_cell: f32,
    inv_radius: f32,
    // The raw iso value (iso times the lattice plateau).
    iso: f32,
    // Field values are summed as u32 fixed point: value * to_fixed; both powers of two.
    to_fixed: f32,
    from_fixed: f32,
    num_active: u32,
    num_bricks: u32,
    // Invocations per particle in the splat: the z-planes its reach can span,
    // floor(2R / cell) + 1, and one more against rounding.
    splat_planes: u32,
    // This window's own slots, and the slots its per-point bindings start at and hold.
    own_first: u32,
    own_slots: u32,
    bound_first: u32,
    bound_slots: u32,
    // The brick z-layers of its own slots (the splat skips particles' planes outside).
    own_bz_lo: u32,
    own_bz_hi: u32,
    // The first vertex and the first triangle that the mesh's own bindings (positions,
    // normals, indices) start at: 0 unless those pass the size limit too, and emission runs
    // in windows of its own.
    vertex_offset: u32,
    triangle_offset: u32,
    // The farthest a particle's metaball reaches from the particle [m]: R, or
    // R (sigma_max + lambda) for the anisotropic kernel (sph-core `SurfaceParams::reach`);
    // `mark` flags the bricks within it.
    reach: f32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> surf: SurfaceParams;

fn brick_index(b: vec3<u32>) -> u32 {
    return b.x + surf.bricks.x * (b.y + surf.bricks.y * b.z);
}

fn brick_coords(b: u32) -> vec3<u32> {
    let bx = surf.bricks.x;
    let by = surf.bricks.y;
    return vec3<u32>(b % bx, (b / bx) % by, b / (bx * by));
}

fn local_index(g: vec3<u32>) -> u32 {
    let l = g % BRICK;
    return l.x + BRICK * (l.y + BRICK * l.z);
}

// Index into this window's per-point bindings of point `local` of slot `slot`, or NONE when
// the slot is not bound.
fn bound_index(slot: u32, local: u32) -> u32 {
    if slot < surf.bound_first || slot - surf.bound_first >= surf.bound_slots {
        return NONE;
    }
    return (slot - surf.bound_first) * BRICK_POINTS + local;
}

// The index into the per-point bindings of this window's own point i (0 ≤ i < own_slots·512),
// and the number of its group of WG points among all groups.
fn own_index(i: u32) -> u32 {
    return (surf.own_first - surf.bound_first) * BRICK_POINTS + i;
}

fn own_group(i: u32) -> u32 {
    return (surf.own_first * BRICK_POINTS + i) / WG;
}

// Points this window owns.
fn own_points() -> u32 {
    return surf.own_slots * BRICK_POINTS;
}

// The invocation of a per-point pass (one invocation a point of this window).
struct PointInvocation {
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
}

// The first own point of the invocation's workgroup and that point's group among all
// groups; x is NONE when the workgroup lies wholly past the window's points. It depends on
// the workgroup only, so the whole workgroup returns on NONE or none of it (the passes have
// barriers).
fn own_workgroup(inv: PointInvocation) -> vec2<u32> {
    let start = workgroup_number(inv.wg, inv.nwg) * WG;
    if start >= own_points() {
        return vec2<u32>(NONE, NONE);
    }
    return vec2<u32>(start, own_group(start));
}

fn local_point(l: u32) -> vec3<u32> {
    return vec3<u32>(l % BRICK, (l / BRICK) % BRICK, l / (BRICK * BRICK));
}

// The fixed-point addend round(x) of a falloff value x = f(s) · to_fixed, 0 where rounding
// put f(s) a hair below 0 near the reach's edge (Rust's `as u32`, the CPU twin's, saturates
// so). WGSL's u32(f32) saturates too, but naga's GLSL output converts without clamping and
// GL leaves a negative float's conversion undefined: Mesa's llvmpipe gave 2^32 − 3, which
// overflowed the field of every mesh made on the GL backend.
fn fixed_addend(x: f32) -> u32 {
    return u32(max(round(x), 0.0));
}

// sph-core `range_within`: the first and last point index within w of coordinate c along an
// axis of origin o and n points, clamped to the grid; empty when x > y.
fn points_within(c: f32, w: f32, o: f32, n: u32) -> vec2<f32> {
    let lo = max(ceil((c - w - o) * surf.inv_cell), 0.0);
    let hi = min(floor((c + w - o) * surf.inv_cell), f32(n) - 1.0);
    return vec2<f32>(lo, hi);
}
