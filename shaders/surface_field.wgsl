// Stage 3 of the surface mesher (Rust: sph-wgpu src/surface/field.rs; CPU twin: sph-core
// surface::field::brick_field).
// The metaball field: each particle adds f(s) = 1 - 6s^5 + 15s^4 - 10s^3, s = r/R, to the
// points within R of it (sph-core `metaball_field`: the same ranges, the same chord of each
// row). The sums are u32 fixed point added with atomics: integer addition is associative, so
// the field is bitwise the same whatever order the particles arrive in. A sum that would pass
// 2^32 sets the overflow word instead of wrapping silently. `splat` adds the isotropic
// kernel's spheres of the particles; `splat_ellipsoids` the anisotropic kernel's stretched
// metaballs (sph-core `add_ellipsoids`, twin `add_brick_ellipsoids`), or the keep step's balls.
#import common
#import surface_particles
#import surface_aniso

@group(0) @binding(2) var<storage, read> brick_map: array<u32>;
@group(0) @binding(3) var<storage, read_write> field: array<atomic<u32>>;
// [vertices, triangles, overflow, unused]; this pass writes only the overflow word.
@group(0) @binding(4) var<storage, read_write> status: array<atomic<u32>, 4>;
@group(0) @binding(5) var<storage, read> ellipsoids: array<Ellipsoid>;

// The index into this window's field of point `row_local` of brick (bx, by, bz), or NONE
// when the brick is not one of this window's own.
fn own_brick_base(bx: u32, by: u32, bz: u32, row_local: u32) -> u32 {
    // Cannot fail (mark flagged every brick a particle reaches); a guard against writing
    // another brick's slot all the same.
    if bx < surf.bricks.x && by < surf.bricks.y && bz < surf.bricks.z {
        let slot = brick_map[brick_index(vec3<u32>(bx, by, bz))];
        if slot != NONE && slot - surf.own_first < surf.own_slots {
            return bound_index(slot, row_local);
        }
    }
    return NONE;
}

fn add_fixed(i: u32, q: u32) {
    let old = atomicAdd(&field[i], q);
    if old > 0xffffffffu - q {
        atomicStore(&status[2], 1u);
    }
}

fn metaball_unclamped(s: f32) -> f32 {
    let s3 = s * s * s;
    return 1.0 + s3 * (-10.0 + s * (15.0 - 6.0 * s));
}

// Adds the sphere of the particle at `p` to row (y, z) of the grid, `dyz2` the squared
// distance of the row from it (less than R^2).
fn splat_row(p: vec3<f32>, y: u32, z: u32, dyz2: f32) {
    let o = surf.origin;
    let rx = points_within(p.x, sqrt(surf.radius * surf.radius - dyz2), o.x, surf.dims.x);
    if rx.x > rx.y {
        return;
    }
    // Along the row only x changes: the brick's slot is looked up once per brick the chord
    // enters, the local index advances by one.
    let by = y / BRICK;
    let bz = z / BRICK;
    let row_local = BRICK * ((y % BRICK) + BRICK * (z % BRICK));
    var bx = NONE;
    var base = NONE;
    for (var x = u32(rx.x); x <= u32(rx.y); x++) {
        let dx = o.x + f32(x) * surf.cell - p.x;
        let s = min(sqrt(dx * dx + dyz2) * surf.inv_radius, 1.0);
        let q = fixed_addend(metaball_unclamped(s) * surf.to_fixed);
        if q == 0u {
            continue;
        }
        if x / BRICK != bx {
            bx = x / BRICK;
            base = own_brick_base(bx, by, bz, row_local);
        }
        if base == NONE {
            continue;
        }
        add_fixed(base + x % BRICK, q);
    }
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
            splat_row(p, y, z, dyz2);
        }
    }
}

@compute @workgroup_size(WG)
fn splat_ellipsoids(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // One invocation per ellipsoid and z-plane of its reach, as `splat`.
    let t = global_index(wg, nwg, lid);
    let i = t / surf.splat_planes;
    if i >= surf.num_particles {
        return;
    }
    let e = ellipsoids[i];
    if e.amplitude == 0.0 {
        return;
    }
    let p = vec3_of(e.centre);
    let d = surf.dims;
    let o = surf.origin;
    let ry = points_within(p.y, e.reach[1], o.y, d.y);
    let rz = points_within(p.z, e.reach[2], o.z, d.z);
    if ry.x > ry.y || rz.x > rz.y {
        return;
    }
    let z = u32(rz.x) + t % surf.splat_planes;
    if z > u32(rz.y) || z / BRICK < surf.own_bz_lo || z / BRICK > surf.own_bz_hi {
        return;
    }
    let n = e.matrix;
    let dz = o.z + f32(z) * surf.cell - p.z;
    for (var y = u32(ry.x); y <= u32(ry.y); y++) {
        let dy = o.y + f32(y) * surf.cell - p.y;
        // The chord of the row inside the ellipsoid: the roots of A dx^2 + 2 b dx + C = 1
        // (sph-core `Ellipsoid::row`).
        let qa = n[0];
        let qb = n[3] * dy + n[4] * dz;
        let qc = (n[1] * dy + 2.0 * n[5] * dz) * dy + n[2] * dz * dz;
        let disc = qb * qb - qa * (qc - 1.0);
        if disc <= 0.0 {
            continue;
        }
        let rx = points_within(p.x - qb / qa, sqrt(disc) / qa, o.x, d.x);
        if rx.x > rx.y {
            continue;
        }
        let by = y / BRICK;
        let bz = z / BRICK;
        let row_local = BRICK * ((y % BRICK) + BRICK * (z % BRICK));
        var bx = NONE;
        var base = NONE;
        for (var x = u32(rx.x); x <= u32(rx.y); x++) {
            let dx = o.x + f32(x) * surf.cell - p.x;
            // s is clamped at 1, where f is exactly 0.
            let s = min(sqrt(max((qa * dx + 2.0 * qb) * dx + qc, 0.0)), 1.0);
            let q = fixed_addend(e.amplitude * metaball_unclamped(s) * surf.to_fixed);
            if q == 0u {
                continue;
            }
            if x / BRICK != bx {
                bx = x / BRICK;
                base = own_brick_base(bx, by, bz, row_local);
            }
            if base == NONE {
                continue;
            }
            add_fixed(base + x % BRICK, q);
        }
    }
}
