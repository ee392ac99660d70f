// Stage 2 of the surface mesher (Rust: sph-wgpu src/surface/bricks.rs; CPU twin: sph-core
// surface::bricks::ActiveBricks).
// Active bricks. `mark`: each particle flags the bricks holding a cell with a corner within
// its reach `surf.reach` (R, or the anisotropic kernel's R (sigma_max + lambda)): cells
// [lo - 1, hi] for the points [lo, hi] it reaches, so every point with a non-zero field,
// every crossed edge and every crossed cell lies in a flagged brick.
// The flags are then scanned (scan.wgsl), and `compact` lists the flagged bricks in index
// order and gives each its slot.
#import common
#import surface_particles

@group(0) @binding(2) var<storage, read_write> flags: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read> offsets: array<u32>;
@group(0) @binding(4) var<storage, read_write> active_bricks: array<u32>;
@group(0) @binding(5) var<storage, read_write> brick_map: array<u32>;
@group(0) @binding(6) var<storage, read_write> num_active: array<u32>;

@compute @workgroup_size(WG)
fn mark(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = global_index(wg, nwg, lid);
    if i >= surf.num_particles {
        return;
    }
    let p = particle_position(i);
    var lo = vec3<u32>(0u);
    var hi = vec3<u32>(0u);
    for (var a = 0u; a < 3u; a++) {
        let r = points_within(p[a], surf.reach, surf.origin[a], surf.dims[a]);
        if r.x > r.y {
            return;
        }
        lo[a] = (max(u32(r.x), 1u) - 1u) / BRICK;
        hi[a] = min(u32(r.y), surf.dims[a] - 2u) / BRICK;
    }
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            for (var x = lo.x; x <= hi.x; x++) {
                atomicStore(&flags[brick_index(vec3<u32>(x, y, z))], 1u);
            }
        }
    }
}

@compute @workgroup_size(WG)
fn compact(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let b = global_index(wg, nwg, lid);
    if b >= surf.num_bricks {
        return;
    }
    let f = atomicLoad(&flags[b]);
    let slot = offsets[b];
    if f != 0u {
        active_bricks[slot] = b;
        brick_map[b] = slot;
    } else {
        brick_map[b] = NONE;
    }
    if b == surf.num_bricks - 1u {
        num_active[0] = slot + f;
    }
}
