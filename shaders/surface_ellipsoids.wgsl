// The anisotropic kernel's ellipsoids (Rust: sph-wgpu src/surface/anisotropy.rs; CPU twin:
// sph-core surface::anisotropy::ellipsoids, whose arithmetic this repeats in the same order,
// so the two agree bit for bit): for each particle, the weighted mean and covariance of its
// neighbours within R (w = 1 - (r/R)^3, itself included), their eigen-decomposition by
// cyclic Jacobi rotations, the clamped stretches and the ellipsoid they make.
#import common
#import surface_particles
#import surface_aniso

@group(0) @binding(3) var<storage, read> start: array<u32>;
@group(0) @binding(4) var<storage, read> order: array<u32>;
@group(0) @binding(5) var<storage, read_write> ellipsoids: array<Ellipsoid>;

// Rust's f32::total_cmp as an i32 key.
fn total_order_key(x: f32) -> i32 {
    let b = bitcast<i32>(x);
    return b ^ bitcast<i32>(bitcast<u32>(b >> 31u) >> 1u);
}

// x.signum() of Rust: -1 for a set sign bit (-0.0 too), else 1.
fn signum(x: f32) -> f32 {
    return select(1.0, -1.0, (bitcast<u32>(x) >> 31u) != 0u);
}

@compute @workgroup_size(WG)
fn ellipsoids_of_particles(id: Invocation) {
    let i = global_index(id.wg, id.nwg, id.lid);
    if i >= surf.num_particles {
        return;
    }
    let xi = particle_position(i);
    // The neighbour sums, relative to x_i, over the 27 cells around it (z, then y slowest,
    // each row of three cells one run of `order`).
    var sw = 0.0;
    var sd = vec3<f32>(0.0);
    // The symmetric sum of w d d^T: xx, yy, zz, xy, xz, yz.
    var sdd = array<f32, 6>(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    var neighbours = 0u;
    let c = vec3<i32>(floor((xi - aniso.cell_origin) * aniso.cell_inv));
    let dims = vec3<i32>(aniso.cell_dims);
    for (var z = max(c.z - 1, 0); z <= min(c.z + 1, dims.z - 1); z++) {
        for (var y = max(c.y - 1, 0); y <= min(c.y + 1, dims.y - 1); y++) {
            let row = u32(dims.x) * (u32(y) + u32(dims.y) * u32(z));
            let x0 = u32(max(c.x - 1, 0));
            let x1 = u32(min(c.x + 1, dims.x - 1));
            let a = start[row + x0];
            let b = start[row + x1 + 1u];
            for (var k = a; k < b; k++) {
                let d = particle_position(order[k]) - xi;
                let d2 = d.x * d.x + d.y * d.y + d.z * d.z;
                if d2 >= aniso.radius2 {
                    continue;
                }
                let q = sqrt(d2) * surf.inv_radius;
                let w = 1.0 - q * q * q;
                sw += w;
                sd += w * d;
                sdd[0] += w * (d.x * d.x);
                sdd[1] += w * (d.y * d.y);
                sdd[2] += w * (d.z * d.z);
                sdd[3] += w * (d.x * d.y);
                sdd[4] += w * (d.x * d.z);
                sdd[5] += w * (d.y * d.z);
                neighbours++;
            }
        }
    }
    // Itself is among the visited (d = 0, w = 1).
    neighbours--;
    let mean = sd / sw;
    let inv_sw = 1.0 / sw;
    let ib = aniso.inv_bulk;
    let cxx = (sdd[0] * inv_sw - mean.x * mean.x) * ib;
    let cyy = (sdd[1] * inv_sw - mean.y * mean.y) * ib;
    let czz = (sdd[2] * inv_sw - mean.z * mean.z) * ib;
    let cxy = (sdd[3] * inv_sw - mean.x * mean.y) * ib;
    let cxz = (sdd[4] * inv_sw - mean.x * mean.z) * ib;
    let cyz = (sdd[5] * inv_sw - mean.y * mean.z) * ib;
    // sph-core `symmetric_eigen`: m[column][row], v the rotations' product.
    var m = array<array<f32, 3>, 3>(
        array<f32, 3>(cxx, cxy, cxz),
        array<f32, 3>(cxy, cyy, cyz),
        array<f32, 3>(cxz, cyz, czz),
    );
    var v = array<array<f32, 3>, 3>(
        array<f32, 3>(1.0, 0.0, 0.0),
        array<f32, 3>(0.0, 1.0, 0.0),
        array<f32, 3>(0.0, 0.0, 1.0),
    );
    for (var sweep = 0u; sweep < 8u; sweep++) {
        let off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
        let diag = m[0][0] * m[0][0] + m[1][1] * m[1][1] + m[2][2] * m[2][2];
        if off <= 1e-12 * diag || off == 0.0 {
            break;
        }
        // The pairs (0, 1), (0, 2), (1, 2).
        for (var r = 0u; r < 3u; r++) {
            let p = select(1u, 0u, r < 2u);
            let q = select(2u, 1u, r == 0u);
            let apq = m[p][q];
            if apq == 0.0 {
                continue;
            }
            let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
            let t = signum(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
            let cs = 1.0 / sqrt(t * t + 1.0);
            let sn = t * cs;
            for (var k = 0u; k < 3u; k++) {
                let mkp = m[k][p];
                let mkq = m[k][q];
                m[k][p] = cs * mkp - sn * mkq;
                m[k][q] = sn * mkp + cs * mkq;
            }
            let rp = m[p];
            let rq = m[q];
            for (var k = 0u; k < 3u; k++) {
                m[p][k] = cs * rp[k] - sn * rq[k];
                m[q][k] = sn * rp[k] + cs * rq[k];
            }
            for (var k = 0u; k < 3u; k++) {
                let vp = v[k][p];
                let vq = v[k][q];
                v[k][p] = cs * vp - sn * vq;
                v[k][q] = sn * vp + cs * vq;
            }
        }
    }
    // Descending by total order, stable (Rust's sort_by on three): axis k goes to its rank,
    // the number of axes before it (a larger key, or an equal one earlier). No element of
    // `ord` is read once written: the swaps of an insertion sort here came out of naga's GLSL
    // output as ord = [2, 2, 2] on the GL backend, every ellipsoid round.
    let keys = array<i32, 3>(
        total_order_key(m[0][0]),
        total_order_key(m[1][1]),
        total_order_key(m[2][2]),
    );
    var ord = array<u32, 3>(0u, 1u, 2u);
    for (var k = 0u; k < 3u; k++) {
        var rank = 0u;
        for (var l = 0u; l < 3u; l++) {
            if keys[l] > keys[k] || (keys[l] == keys[k] && l < k) {
                rank++;
            }
        }
        ord[rank] = k;
    }
    // sph-core `stretches`.
    var sigma = array<f32, 3>(aniso.isolated, aniso.isolated, aniso.isolated);
    if neighbours >= aniso.min_neighbours {
        let s1 = sqrt(max(m[ord[0]][ord[0]], 0.0));
        for (var k = 0u; k < 3u; k++) {
            let s = max(sqrt(max(m[ord[k]][ord[k]], 0.0)), s1 / aniso.max_ratio);
            sigma[k] = clamp(s, aniso.isolated, aniso.max_stretch);
        }
    }
    // sph-core `ellipsoid`: axis k is column ord[k] of v.
    let radius = surf.radius;
    var inv = array<f32, 3>();
    var col = array<vec3<f32>, 3>();
    for (var k = 0u; k < 3u; k++) {
        inv[k] = 1.0 / (sigma[k] * sigma[k] * radius * radius);
        col[k] = vec3<f32>(v[0][ord[k]], v[1][ord[k]], v[2][ord[k]]);
    }
    var n = array<f32, 6>();
    let pairs = array<vec2<u32>, 6>(
        vec2<u32>(0u, 0u), vec2<u32>(1u, 1u), vec2<u32>(2u, 2u),
        vec2<u32>(0u, 1u), vec2<u32>(0u, 2u), vec2<u32>(1u, 2u),
    );
    for (var e = 0u; e < 6u; e++) {
        let a = pairs[e].x;
        let b = pairs[e].y;
        n[e] = inv[0] * col[0][a] * col[0][b] + inv[1] * col[1][a] * col[1][b]
            + inv[2] * col[2][a] * col[2][b];
    }
    var reach = array<f32, 3>();
    for (var a = 0u; a < 3u; a++) {
        reach[a] = radius * sqrt(sigma[0] * sigma[0] * col[0][a] * col[0][a]
            + sigma[1] * sigma[1] * col[1][a] * col[1][a]
            + sigma[2] * sigma[2] * col[2][a] * col[2][a]);
    }
    let centre = xi + aniso.smoothing * mean;
    ellipsoids[i] = Ellipsoid(
        array<f32, 3>(centre.x, centre.y, centre.z),
        1.0 / (sigma[0] * sigma[1] * sigma[2]),
        n,
        reach,
        array<f32, 3>(xi.x, xi.y, xi.z),
    );
}
