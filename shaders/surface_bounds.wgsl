// Stage 1 of the surface mesher (Rust: sph-wgpu src/surface/bounds.rs; CPU twin: sph-core
// surface::bounds).
// Bounding box of the particles for the surface grid, as order-preserving u32 keys reduced
// with atomic min/max (exact, so the box and the grid equal those sph-core computes from
// the same positions). Non-finite positions are counted, and the first one's index kept.
#import common
#import surface_particles

struct Bounds {
    lo: array<atomic<u32>, 3>,
    hi: array<atomic<u32>, 3>,
    non_finite: atomic<u32>,
    first_non_finite: atomic<u32>,
}

@group(0) @binding(2) var<storage, read_write> bounds: Bounds;

var<workgroup> wg_lo: array<atomic<u32>, 3>;
var<workgroup> wg_hi: array<atomic<u32>, 3>;

// Orders like the floats: negative values flipped entirely, positive ones with the sign set.
fn order_key(x: f32) -> u32 {
    let b = bitcast<u32>(x);
    return select(b | 0x80000000u, ~b, (b & 0x80000000u) != 0u);
}

@compute @workgroup_size(WG)
fn bounds_reduce(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    if lid < 3u {
        atomicStore(&wg_lo[lid], 0xffffffffu);
        atomicStore(&wg_hi[lid], 0u);
    }
    workgroupBarrier();
    let i = global_index(wg, nwg, lid);
    if i < surf.num_particles {
        let p = particle_position(i);
        if non_finite3(p) {
            atomicAdd(&bounds.non_finite, 1u);
            atomicMin(&bounds.first_non_finite, i);
        } else {
            for (var a = 0u; a < 3u; a++) {
                atomicMin(&wg_lo[a], order_key(p[a]));
                atomicMax(&wg_hi[a], order_key(p[a]));
            }
        }
    }
    workgroupBarrier();
    if lid < 3u {
        atomicMin(&bounds.lo[lid], atomicLoad(&wg_lo[lid]));
        atomicMax(&bounds.hi[lid], atomicLoad(&wg_hi[lid]));
    }
}
