// Stage 3 of the surface mesher (Rust: sph-wgpu src/surface/field.rs; CPU twin: sph-core
// surface::field::brick_field).
// The metaball field: each particle adds f(s) = 1 - 6s^5 + 15s^4 - 10s^3, s = r/R, to the
// points within R of it (sph-core `metaball_field`: the same ranges, the same chord of each
// row). The sums are u32 fixed point added with atomics: integer addition is associative, so
// the field is bitwise the same whatever order the particles arrive in. A sum that would pass
// 2^32 sets the overflow word instead of wrapping silently.
#import common
#import surface_particles

@group(0) @binding(2) var<storage, read> brick_map: array<u32>;
@group(0) @binding(3) var<storage, read_write> field: array<atomic<u32>>;
// [vertices, triangles, overflow, unused]; this pass writes only the overflow word.
@group(0) @binding(4) var<storage, read_write> status: array<atomic<u32>, 4>;

fn metaball_unclamped(s: f32) -> f32 {
    let s3 = s * s * s;
    return 1.0 + s3 * (-10.0 + s * (15.0 - 6.0 * s));
}

@compute @workgroup_size(WG)
fn splat(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // One invocation per particle and z-plane of its reach, so that the work per invocation
    // stays small whatever R/cell is.
    let t = global_index(wg, nwg, lid);
    let i = t / surf.splat_planes;
    if i >= surf.num_particles {
        return;
    }
    let p = particle_position(i);
    let d = surf.dims;
    let o = surf.origin;
    let r2 = surf.radius * surf.radius;
    let ry = points_within(p.y, surf.radius, o.y, d.y);
    let rz = points_within(p.z, surf.radius, o.z, d.z);
    if ry.x > ry.y || rz.x > rz.y {
        return;
    }
    let z = u32(rz.x) + t % surf.splat_planes;
    // This window adds only to its own bricks, which lie in z-layers own_bz_lo..own_bz_hi.
    if z <= u32(rz.y) && z / BRICK >= surf.own_bz_lo && z / BRICK <= surf.own_bz_hi {
        let dz = o.z + f32(z) * surf.cell - p.z;
        let dz2 = dz * dz;
        for (var y = u32(ry.x); y <= u32(ry.y); y++) {
            let dy = o.y + f32(y) * surf.cell - p.y;
            let dyz2 = dy * dy + dz2;
            if dyz2 >= r2 {
                continue;
            }
            let rx = points_within(p.x, sqrt(r2 - dyz2), o.x, d.x);
            if rx.x > rx.y {
                continue;
            }
            // Along the row only x changes: the brick's slot is looked up once per brick
            // the chord enters, the local index advances by one.
            let by = y / BRICK;
            let bz = z / BRICK;
            let row_local = BRICK * ((y % BRICK) + BRICK * (z % BRICK));
            var bx = NONE;
            var base = NONE;
            for (var x = u32(rx.x); x <= u32(rx.y); x++) {
                let dx = o.x + f32(x) * surf.cell - p.x;
                let s = min(sqrt(dx * dx + dyz2) * surf.inv_radius, 1.0);
                let q = u32(round(metaball_unclamped(s) * surf.to_fixed));
                if q == 0u {
                    continue;
                }
                if x / BRICK != bx {
                    bx = x / BRICK;
                    base = NONE;
                    // Cannot fail (mark flagged every brick this particle reaches); a guard
                    // against writing another brick's slot all the same.
                    if bx < surf.bricks.x && by < surf.bricks.y && bz < surf.bricks.z {
                        let slot = brick_map[brick_index(vec3<u32>(bx, by, bz))];
                        if slot != NONE && slot - surf.own_first < surf.own_slots {
                            base = bound_index(slot, row_local);
                        }
                    }
                }
                if base == NONE {
                    continue;
                }
                let old = atomicAdd(&field[base + x % BRICK], q);
                if old > 0xffffffffu - q {
                    atomicStore(&status[2], 1u);
                }
            }
        }
    }
}
