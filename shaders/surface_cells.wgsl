// Classification of every point of the active bricks: how many of its three edges (+x, +y,
// +z) cross the iso value (one vertex each) and how many triangles its cell (the cell whose
// lowest corner it is) emits. Both counts are scanned (scan.wgsl) into each point's first
// vertex and first triangle; `totals` then writes the mesh's sizes.
#import common
#import surface_field

@group(0) @binding(5) var<storage, read_write> vertex_count: array<u32>;
@group(0) @binding(6) var<storage, read_write> triangle_count: array<u32>;
@group(0) @binding(7) var<storage, read> vertex_base: array<u32>;
@group(0) @binding(8) var<storage, read> triangle_base: array<u32>;
// [vertices, triangles, overflow, unused]
@group(0) @binding(9) var<storage, read_write> status: array<u32, 4>;
// Per point: its cell's case (bits 0-7, 0 where it has no cell) and which of its edges are
// crossed (bits 8-10), so that emission reads one word instead of the field at 8 corners.
@group(0) @binding(10) var<storage, read_write> point_info: array<u32>;

@compute @workgroup_size(WG)
fn classify(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = global_index(wg, nwg, lid);
    if i >= surf.num_active * BRICK_POINTS {
        return;
    }
    let gp = active_point(i);
    var vertices = 0u;
    var triangles = 0u;
    var info = 0u;
    if gp.w != 0u {
        let g = gp.xyz;
        let here = inside_at(g);
        for (var a = 0u; a < 3u; a++) {
            if crossed(g, a, here) {
                vertices += 1u;
                info |= 1u << (8u + a);
            }
        }
        if all(g + vec3<u32>(1u) < surf.dims) {
            let c = cell_case(g);
            triangles = tables.cases[c].z;
            info |= c;
        }
    }
    vertex_count[i] = vertices;
    triangle_count[i] = triangles;
    point_info[i] = info;
}

@compute @workgroup_size(1)
fn totals() {
    let n = surf.num_active * BRICK_POINTS;
    if n == 0u {
        status[0] = 0u;
        status[1] = 0u;
        return;
    }
    status[0] = vertex_base[n - 1u] + vertex_count[n - 1u];
    status[1] = triangle_base[n - 1u] + triangle_count[n - 1u];
}
