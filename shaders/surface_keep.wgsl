// The anisotropic kernel's keep step (Rust: sph-wgpu src/surface/anisotropy.rs; CPU twin:
// sph-core surface::anisotropy::brick_keep): every particle whose point the field of the
// ellipsoids leaves below gamma * iso gets a small ball (radius k_n R, at the particle) that
// lifts the point to that, so sparse spray stays in the mesh. The field is read as the cell
// passes read it (trilinear, as sph-core `ScalarField::sample`); the balls are splatted
// afterwards (`splat_ellipsoids` of surface_field.wgsl), so every particle reads the field
// of the ellipsoids alone. In windows, the window that owns the brick of a particle's cell
// handles it (its cell's corners lie in that brick or the next, which the window binds).
#import common
#import surface_points
#import surface_aniso

@group(0) @binding(5) var<storage, read> ellipsoids: array<Ellipsoid>;
// One entry per particle, zero (amplitude 0, no ball) unless the particle needs one.
@group(0) @binding(6) var<storage, read_write> keep: array<Ellipsoid>;

@compute @workgroup_size(WG)
fn keep_particles(inv: Invocation) {
    let j = global_index(inv.wg, inv.nwg, inv.lid);
    if j >= surf.num_particles {
        return;
    }
    let p = vec3_of(ellipsoids[j].particle);
    let u = (p - surf.origin) / surf.cell;
    let d = surf.dims;
    if any(d < vec3<u32>(2u)) || any(u < vec3<f32>(0.0)) || any(u > vec3<f32>(d - 1u)) {
        return;
    }
    let i = min(vec3<u32>(floor(u)), d - 2u);
    let slot = brick_map[brick_index(i / BRICK)];
    if slot == NONE || slot - surf.own_first >= surf.own_slots {
        return;
    }
    let t = u - vec3<f32>(i);
    let x00 = lerp(field_at(i), field_at(i + vec3<u32>(1u, 0u, 0u)), t.x);
    let x10 = lerp(field_at(i + vec3<u32>(0u, 1u, 0u)), field_at(i + vec3<u32>(1u, 1u, 0u)), t.x);
    let x01 = lerp(field_at(i + vec3<u32>(0u, 0u, 1u)), field_at(i + vec3<u32>(1u, 0u, 1u)), t.x);
    let x11 = lerp(field_at(i + vec3<u32>(0u, 1u, 1u)), field_at(i + vec3<u32>(1u, 1u, 1u)), t.x);
    let phi = lerp(lerp(x00, x10, t.y), lerp(x01, x11, t.y), t.z);
    if phi < aniso.keep_floor {
        let r = aniso.keep_radius;
        let n = aniso.keep_inv2;
        keep[j] = Ellipsoid(
            array<f32, 3>(p.x, p.y, p.z),
            aniso.keep_floor - phi,
            array<f32, 6>(n, n, n, 0.0, 0.0, 0.0),
            array<f32, 3>(r, r, r),
            array<f32, 3>(p.x, p.y, p.z),
        );
    }
}

// a + (b - a) t, in this order (as sph-core's sample; mix() may round otherwise).
fn lerp(a: f32, b: f32, t: f32) -> f32 {
    return a + (b - a) * t;
}
