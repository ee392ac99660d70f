// Stage 5 of the surface mesher (Rust: sph-wgpu src/surface/emit.rs; CPU twin: sph-core
// surface::marching_cubes, in point order).
// Emission. Each workgroup takes one group of WG points (see surface_cells.wgsl) and scans
// their counts again in workgroup memory, from the group's scanned first vertex or triangle.
// `vertices`: one vertex per crossed edge at its place, linearly
// interpolated along the edge, with the normal -grad f from central differences at both ends
// (sph-core `marching_cubes`). `triangles`: each cell's triangles from the case table, each
// corner the vertex of its edge, found by the edge's lower point and axis, so cells sharing an
// edge share its vertex (welded). Triangles run counter-clockwise seen from outside.
#import common
#import surface_points
#import tile_scan

// Each point's first vertex: written by `vertices`, read by `triangles` for the corners that
// lie on other points' edges (other groups' too).
@group(0) @binding(5) var<storage, read_write> vertex_base: array<u32>;
// Each group's first vertex and first triangle, one entry more than there are groups (the
// totals), so that a group's count is the difference of two entries: a group with nothing to
// emit (most, inside or outside the fluid) is skipped whole, before its scan.
@group(0) @binding(6) var<storage, read> group_vertex_base: array<u32>;
@group(0) @binding(11) var<storage, read> group_triangle_base: array<u32>;
@group(0) @binding(7) var<storage, read_write> positions: array<f32>;
@group(0) @binding(8) var<storage, read_write> normals: array<f32>;
@group(0) @binding(9) var<storage, read_write> indices: array<u32>;
// From `classify`: case (bits 0-7) and crossed edges (bits 8-10) of each point.
@group(0) @binding(10) var<storage, read> point_info: array<u32>;

// sph-core `ScalarField::gradient`: central differences, one-sided on the grid's faces.
fn gradient(g: vec3<u32>) -> vec3<f32> {
    var grad = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a++) {
        let e = unit(a);
        let m = select(g - e, g, g[a] == 0u);
        let p = select(g + e, g, g[a] + 1u >= surf.dims[a]);
        let steps = p[a] - m[a];
        if steps != 0u {
            grad[a] = (field_at(p) - field_at(m)) / (f32(steps) * surf.cell);
        }
    }
    return grad;
}

@compute @workgroup_size(WG)
fn vertices(inv: PointInvocation) {
    let w = own_workgroup(inv);
    if w.x == NONE { return; }
    // A group with nothing to emit (most, inside or outside the fluid) is skipped whole.
    if group_vertex_base[w.y + 1u] == group_vertex_base[w.y] { return; }
    var edges = 0u;
    let i = w.x + inv.lid;
    if i < own_points() {
        edges = crossed_edges(point_info[own_index(i)]);
    }
    let first = group_vertex_base[w.y] + tile_exclusive_scan(inv.lid, countOneBits(edges)).x;
    if edges == 0u {
        return;
    }
    vertex_base[own_index(i)] = first;
    let g = active_point(i).xyz;
    let f0 = field_at(g);
    let here = f0 >= surf.iso;
    var v = first;
    for (var a = 0u; a < 3u; a++) {
        if (edges & (1u << a)) == 0u {
            continue;
        }
        let q = g + unit(a);
        let f1 = field_at(q);
        let t = clamp((surf.iso - f0) / (f1 - f0), 0.0, 1.0);
        var p = surf.origin + vec3<f32>(g) * surf.cell;
        p[a] += t * surf.cell;
        let g0 = gradient(g);
        let grad = g0 + (gradient(q) - g0) * t;
        let len = length(grad);
        var n = vec3<f32>(0.0);
        if len > 0.0 && !non_finite(1.0 / len) {
            n = -grad * (1.0 / len);
        } else {
            // No gradient to go by: from the inside end to the outside end.
            n[a] = select(-1.0, 1.0, here);
        }
        positions[3u * (v - surf.vertex_offset)] = p.x;
        positions[3u * (v - surf.vertex_offset) + 1u] = p.y;
        positions[3u * (v - surf.vertex_offset) + 2u] = p.z;
        normals[3u * (v - surf.vertex_offset)] = n.x;
        normals[3u * (v - surf.vertex_offset) + 1u] = n.y;
        normals[3u * (v - surf.vertex_offset) + 2u] = n.z;
        v += 1u;
    }
}

// The vertex on edge (g, axis): the point's first vertex plus its crossed edges of lower axis.
fn edge_vertex(g: vec3<u32>, axis: u32) -> u32 {
    let k = point_slot_index(g);
    let lower = crossed_edges(point_info[k]) & ((1u << axis) - 1u);
    return vertex_base[k] + countOneBits(lower);
}

@compute @workgroup_size(WG)
fn triangles(inv: PointInvocation) {
    let w = own_workgroup(inv);
    if w.x == NONE { return; }
    if group_triangle_base[w.y + 1u] == group_triangle_base[w.y] { return; }
    var c = vec4<u32>(0u);
    let i = w.x + inv.lid;
    if i < own_points() {
        c = tables.cases[point_info[own_index(i)] & POINT_CASE_MASK];
    }
    let base = group_triangle_base[w.y] + tile_exclusive_scan(inv.lid, c.z).x;
    if c.z == 0u {
        return;
    }
    let g = active_point(i).xyz;
    for (var t = 0u; t < c.z; t++) {
        for (var k = 0u; k < 3u; k++) {
            let slot = 3u * t + k;
            let word = select(c.x, c.y, slot >= 8u);
            let edge = (word >> (4u * (slot % 8u))) & 15u;
            let e = tables.edges[edge];
            indices[3u * (base + t - surf.triangle_offset) + k] = edge_vertex(g + e.xyz, e.w);
        }
    }
}
