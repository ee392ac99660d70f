// Density (with the mirror ghosts of the walls when wall_correction is on), pressure and
// neighbour count of every particle, over the 27 cells around it (reference::density).
// Works on the sorted copy in place: each invocation writes only its own density (the w of
// its sorted_pos; the pressure is derived from it where read) and reads only positions.
#import common
#import kernels
#import neighbours

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sorted_pos: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> neighbours: array<u32>;

struct Sum {
    value: f32,
    count: u32,
}

// Adds the kernel values of the real particles near y (the 27 cells around y's cell) to a
// running sum, in the CPU's order, so that both round alike.
fn kernel_sum(y: vec3<f32>, start: Sum) -> Sum {
    var s = start;
    let b = rows_around(params, y);
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = segment_slots(params, b, seg);
        for (var k = slots.x; k < slots.y; k++) {
            let d = y - sorted_pos[k].xyz;
            let r2 = dot(d, d);
            if r2 < params.h2 {
                s.value += density_kernel(params, r2);
                s.count += 1u;
            }
        }
    }
    return s;
}

@compute @workgroup_size(WG)
fn density(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let xi = sorted_pos[i].xyz;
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
    sorted_pos[i].w = rho;
    // The particle itself is among its candidates; a NaN position finds nobody, not even itself.
    neighbours[i] = select(0u, own.count - 1u, own.count > 0u);
}
