// Density (with the mirror ghosts of the walls when wall_correction is on), pressure and
// neighbour count of every particle, over the 27 cells around it (reference::passes::density).
// Works on the sorted particles in place: each invocation writes only its own density and
// pressure and reads only positions.
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted: array<Particle>;
@group(0) @binding(2) var<storage, read> cell_start: array<u32>;
@group(0) @binding(3) var<storage, read> cell_end: array<u32>;
@group(0) @binding(4) var<storage, read_write> neighbours: array<u32>;

struct Sum {
    value: f32,
    count: u32,
}

// Adds the kernel values of the real particles near y (the 27 cells around y's cell) to a
// running sum, in the CPU's order, so that both round alike.
fn kernel_sum(y: vec3<f32>, start: Sum) -> Sum {
    var s = start;
    let b = cell_box(params, cell_of(params, y));
    for (var x = b.lo.x; x <= b.hi.x; x++) {
        for (var yy = b.lo.y; yy <= b.hi.y; yy++) {
            let first = cell_hash(params, vec3<u32>(x, yy, b.lo.z));
            let last = cell_hash(params, vec3<u32>(x, yy, b.hi.z));
            let e = cell_end[last];
            for (var k = cell_start[first]; k < e; k++) {
                let d = y - sorted[k].pos;
                let r2 = dot(d, d);
                if r2 < params.h2 {
                    s.value += density_kernel(params, r2);
                    s.count += 1u;
                }
            }
        }
    }
    return s;
}

@compute @workgroup_size(WG)
fn density(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = global_index(wg, nwg, lid);
    if i >= params.num_particles {
        return;
    }
    let xi = sorted[i].pos;
    let own = kernel_sum(xi, Sum(0.0, 0u));
    var sum = own;
    if params.wall_correction != 0u {
        let m = mirrors_of(params, xi);
        for (var a = 0u; a < m.count.x; a++) {
            for (var b = 0u; b < m.count.y; b++) {
                for (var d = 0u; d < m.count.z; d++) {
                    if a == 0u && b == 0u && d == 0u {
                        continue;
                    }
                    sum = kernel_sum(mirror_position(mirror_at(m, a, b, d), xi), sum);
                }
            }
        }
    }
    let rho = params.mass * sum.value;
    sorted[i].density = rho;
    sorted[i].pressure = pressure_of(params, rho);
    // The particle itself is among its candidates; a NaN position finds nobody, not even itself.
    neighbours[i] = select(0u, own.count - 1u, own.count > 0u);
}
