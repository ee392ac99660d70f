// The one-submission path of the surface mesher (Rust: sph-wgpu src/surface/args.rs and
// fast.rs; CPU twin of its workgroup split: `sph_wgpu::surface::args::point_groups`, which is
// the staged path's `split_groups`).
// Stages 3-5 are sized on the GPU from the counts the earlier stages wrote, so that nothing
// comes back between stages. Buffers are sized on the CPU from capacities kept across
// frames; these two single-invocation passes hold every stage to them:
// `frame_args`, after the active bricks: the active count against the slot capacity. Within
// it, the frame's parameters with that count (num_active, own_slots, bound_slots: one window
// of all slots, all brick layers) go to `frame_params`, which the encoder copies into the uniform block that
// the later passes read, and the per-point passes' workgroups go to `args[0..3]`. Past it,
// the overflow word is set and the count 0 is written instead, so that no later pass writes
// (the splat and the keep pass skip slots past own_slots, the per-point passes get no
// workgroups).
// `mesh_args`, after the totals: the mesh's vertices and triangles against their capacities;
// within them emission gets the per-point workgroups in `args[4..7]`, past them none and the
// overflow word. The CPU reads `fast` (with the totals) and, on an overflow, grows the
// capacities and meshes the frame again on the staged path.
#import common
#import surface

// Matches `sph_wgpu::surface::GpuFastCaps` (a layout test checks size and offsets).
struct FastCaps {
    // Active-brick slots the per-point buffers hold.
    slots: u32,
    // Vertices and triangles the mesh's buffers hold.
    vertices: u32,
    triangles: u32,
    // max_compute_workgroups_per_dimension: grids past it are split over y.
    max_groups: u32,
}

@group(0) @binding(1) var<storage, read> num_active: array<u32>;
@group(0) @binding(2) var<storage, read> caps: FastCaps;
@group(0) @binding(3) var<storage, read_write> frame_params: SurfaceParams;
// Two indirect dispatches (x, y, z, unused): the per-point passes of stages 3-4, emission.
@group(0) @binding(4) var<storage, read_write> args: array<u32, 8>;
// [active bricks, slot overflow, mesh overflow, unused]
@group(0) @binding(5) var<storage, read_write> fast: array<u32, 4>;
// The cell stage's totals: [vertices, triangles, field overflow, unused].
@group(0) @binding(6) var<storage, read> status: array<u32, 4>;

// Workgroups of WG points over `slots` slots, as `split_groups` of pipelines.rs splits them:
// x up to the limit, y the rest.
fn point_groups(slots: u32) -> vec3<u32> {
    let groups = slots * (BRICK_POINTS / WG);
    if groups == 0u {
        return vec3<u32>(0u);
    }
    let x = min(groups, caps.max_groups);
    return vec3<u32>(x, (groups + x - 1u) / x, 1u);
}

fn write_args(at: u32, g: vec3<u32>) {
    args[at] = g.x;
    args[at + 1u] = g.y;
    args[at + 2u] = g.z;
    args[at + 3u] = 0u;
}

@compute @workgroup_size(1)
fn frame_args() {
    let n = num_active[0];
    let fits = n <= caps.slots;
    let slots = select(0u, n, fits);
    var p = surf;
    p.num_active = slots;
    p.own_first = 0u;
    p.own_slots = slots;
    p.bound_first = 0u;
    p.bound_slots = slots;
    p.own_bz_lo = 0u;
    p.own_bz_hi = NONE;
    frame_params = p;
    write_args(0u, point_groups(slots));
    fast[0] = n;
    fast[1] = select(1u, 0u, fits);
    fast[2] = 0u;
    fast[3] = 0u;
}

@compute @workgroup_size(1)
fn mesh_args() {
    let fits = status[0] <= caps.vertices && status[1] <= caps.triangles;
    write_args(4u, select(vec3<u32>(0u), point_groups(surf.own_slots), fits));
    fast[2] = select(1u, 0u, fits);
}
