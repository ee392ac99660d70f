// Stage 4 of the surface mesher (Rust: sph-wgpu src/surface/cells.rs; CPU twin: sph-core
// surface::cells::classify).
// Classification of every point of the active bricks: how many of its three edges (+x, +y,
// +z) cross the iso value (one vertex each) and how many triangles its cell (the cell whose
// lowest corner it is) emits. The counts are summed per workgroup of WG points (a "group"),
// and the group sums scanned (scan.wgsl) into each group's first vertex and first triangle
// (over one entry more than there are groups, left 0, so the last entry is the total);
// emission scans the points of a group again in workgroup memory (surface_emit.wgsl). So no
// per-point count or offset array is kept, and the long scans run over groups, not points.
// `totals` then writes the mesh's sizes.
#import common
#import surface_points
#import tile_scan

@group(0) @binding(5) var<storage, read_write> group_vertices: array<u32>;
@group(0) @binding(6) var<storage, read_write> group_triangles: array<u32>;
@group(0) @binding(7) var<storage, read> group_vertex_base: array<u32>;
@group(0) @binding(8) var<storage, read> group_triangle_base: array<u32>;
// [vertices, triangles, overflow, unused]
@group(0) @binding(9) var<storage, read_write> status: array<u32, 4>;
// Per point: its cell's case (bits 0-7, 0 where it has no cell) and which of its edges are
// crossed (bits 8-10), so that emission reads one word instead of the field at 8 corners.
@group(0) @binding(10) var<storage, read_write> point_info: array<u32>;

@compute @workgroup_size(WG)
fn classify(inv: PointInvocation) {
    let w = own_workgroup(inv);
    if w.x == NONE { return; }
    let i = w.x + inv.lid;
    var vertices = 0u;
    var triangles = 0u;
    if i < own_points() {
        var info = 0u;
        let gp = active_point(i);
        if gp.w != 0u {
            let g = gp.xyz;
            let here = inside_at(g);
            for (var a = 0u; a < 3u; a++) {
                if crossed(g, a, here) {
                    vertices += 1u;
                    info |= 1u << (POINT_EDGES + a);
                }
            }
            if all(g + vec3<u32>(1u) < surf.dims) {
                let c = cell_case(g);
                triangles = tables.cases[c].z;
                info |= c;
            }
        }
        point_info[own_index(i)] = info;
    }
    // Both sums in one scan: at most 3 * WG vertices and 5 * WG triangles, 16 bits each.
    let sums = tile_exclusive_scan(inv.lid, vertices | (triangles << 16u)).y;
    if inv.lid == 0u {
        group_vertices[w.y] = sums & 0xffffu;
        group_triangles[w.y] = sums >> 16u;
    }
}

@compute @workgroup_size(1)
fn totals() {
    let n = (surf.num_active * BRICK_POINTS + WG - 1u) / WG;
    status[0] = group_vertex_base[n];
    status[1] = group_triangle_base[n];
}
