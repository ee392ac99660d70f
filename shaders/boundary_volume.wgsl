// Each boundary particle's psi_b = m Sigma_plane / sum_b' W(x_b - x_b') over the boundary
// particles in the 27 cells around it, itself included (reference::boundary::boundary_volume):
// after each placement where a moving body shares the scene with another, whose particles it
// may approach. Over the boundary particles, in place (each writes only its own psi).
#import common
#import kernels
#import boundary

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(6) var<storage, read_write> boundary: array<BoundaryParticle>;

@compute @workgroup_size(WG)
fn boundary_volume(inv: Invocation) {
    let k = invocation_index(inv);
    if k >= bparams.count {
        return;
    }
    let xb = boundary[k].pos;
    var sum = 0.0;
    let b = rows_around(params, xb);
    for (var seg = 0u; seg < segment_count(b); seg++) {
        let slots = boundary_segment_slots(params, b, seg);
        for (var j = slots.x; j < slots.y; j++) {
            let d = xb - boundary[j].pos;
            let r2 = dot(d, d);
            if r2 < params.h2 {
                sum += density_kernel(params, r2);
            }
        }
    }
    boundary[k].psi = bparams.volume_scale / sum;
}
