// The positions alone, by particle id and packed (three f32 each), for
// `Simulation::read_positions`: a quarter of the state buffer's bytes cross to the CPU, and
// no CPU loop puts them in id order. A particle whose id is not below the count is left out
// (the diagnostics' `bad_id` counts them; `read_particles` refuses them).
#import common

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> particles: array<Particle>;
@group(0) @binding(2) var<storage, read_write> positions: array<f32>;

@compute @workgroup_size(WG)
fn positions_by_id(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= params.num_particles {
        return;
    }
    let p = particles[i];
    if p.id >= params.num_particles {
        return;
    }
    positions[3u * p.id] = p.pos.x;
    positions[3u * p.id + 1u] = p.pos.y;
    positions[3u * p.id + 2u] = p.pos.z;
}
