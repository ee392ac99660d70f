// Test-only: evaluates shared/kernels.wgsl for given pairs, so that a GPU test holds the GPU's
// kernels to sph_core::kernels::Kernels (crates/sph-wgpu/tests/passes.rs). Not part of a step.
#import common
#import kernels

// One pair: r^2 and the two particles' densities and pressures.
struct Sample {
    r2: f32,
    rhoi: f32,
    pi: f32,
    rhoj: f32,
    pj: f32,
}

struct Kernel {
    density: f32,
    gradient: f32,
    pressure: f32,
    viscosity: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> samples: array<Sample>;
@group(0) @binding(2) var<storage, read_write> kernels: array<Kernel>;

@compute @workgroup_size(WG)
fn probe(inv: Invocation) {
    let i = invocation_index(inv);
    if i >= arrayLength(&samples) {
        return;
    }
    let s = samples[i];
    // As the force pass takes |r|.
    let len = sqrt(s.r2);
    kernels[i] = Kernel(
        density_kernel(params, s.r2),
        gradient_factor(params, len),
        pressure_factor(params, s.pi, s.rhoi, s.pj, s.rhoj),
        viscosity_factor(params, len, s.rhoi, s.rhoj),
    );
}
