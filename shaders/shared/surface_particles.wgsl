// The particle positions the per-particle surface passes read: three f32 at every
// `surf.stride` words (12 for the simulation's `Particle`, 3 for packed positions).
#import surface

@group(0) @binding(1) var<storage, read> particles: array<f32>;

fn particle_position(i: u32) -> vec3<f32> {
    let k = i * surf.stride;
    return vec3<f32>(particles[k], particles[k + 1u], particles[k + 2u]);
}
