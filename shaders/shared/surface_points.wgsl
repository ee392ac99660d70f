// The sampled field as the cell passes read it: the brick map (slot of each brick, or NONE),
// the active list (brick of each slot) and one fixed-point value per point of each slot.
#import surface

@group(0) @binding(1) var<storage, read> brick_map: array<u32>;
@group(0) @binding(2) var<storage, read> active_bricks: array<u32>;
@group(0) @binding(3) var<storage, read> field: array<u32>;

// Index of point g in this window's per-point bindings (field, case, first vertex), or NONE
// when its brick is not active (or, which the windows rule out, not bound).
fn point_slot_index(g: vec3<u32>) -> u32 {
    let b = g / BRICK;
    if any(b >= surf.bricks) {
        return NONE;
    }
    let slot = brick_map[brick_index(b)];
    if slot == NONE {
        return NONE;
    }
    return bound_index(slot, local_index(g));
}

// The raw field at point g (0 outside the active bricks, where no particle reaches).
fn field_at(g: vec3<u32>) -> f32 {
    let i = point_slot_index(g);
    if i == NONE {
        return 0.0;
    }
    return f32(field[i]) * surf.from_fixed;
}

fn inside_at(g: vec3<u32>) -> bool {
    return field_at(g) >= surf.iso;
}

// The grid point of this window's own point i; w = 0 where the point lies past the grid
// (bricks at the far faces are partly outside).
fn active_point(i: u32) -> vec4<u32> {
    let b = active_bricks[surf.own_first + i / BRICK_POINTS];
    let g = brick_coords(b) * BRICK + local_point(i % BRICK_POINTS);
    return vec4<u32>(g, select(0u, 1u, all(g < surf.dims)));
}

// A point's info word (written by `classify`, read by emission): its cell's case in the
// bits of POINT_CASE_MASK (0 where it has no cell), its crossed edges (bit POINT_EDGES + axis).
// sph-core `surface::cells` writes the same words.
const POINT_CASE_MASK: u32 = 0xffu;
const POINT_EDGES: u32 = 8u;

fn crossed_edges(info: u32) -> u32 {
    return (info >> POINT_EDGES) & 7u;
}

fn unit(axis: u32) -> vec3<u32> {
    var e = vec3<u32>(0u);
    e[axis] = 1u;
    return e;
}

// True when grid edge (g, axis) crosses the iso value (its far end is on the grid).
fn crossed(g: vec3<u32>, axis: u32, here: bool) -> bool {
    let q = g + unit(axis);
    return q[axis] < surf.dims[axis] && inside_at(q) != here;
}

// The marching cubes tables of sph-core's `surface::tables`, uploaded from Rust. Matches
// `sph_wgpu::surface::GpuTables`.
struct Tables {
    // Per case: triangle corners as edge numbers, 4 bits each (15 ends the list), in x and y;
    // the triangle count in z.
    cases: array<vec4<u32>, 256>,
    // Per edge: the offset of its lower point from the cell's lowest point (xyz), its axis (w).
    edges: array<vec4<u32>, 12>,
    // Per corner: its offset from the cell's lowest point.
    corners: array<vec4<u32>, 8>,
}

@group(0) @binding(4) var<storage, read> tables: Tables;

// Case index of the cell whose lowest point is g: bit k set when corner k is outside.
fn cell_case(g: vec3<u32>) -> u32 {
    var case_index = 0u;
    for (var k = 0u; k < 8u; k++) {
        if !inside_at(g + tables.corners[k].xyz) {
            case_index |= 1u << k;
        }
    }
    return case_index;
}
