// The smoothing kernels: the GPU's twin of sph_core::kernels::Kernels and the only WGSL kernel
// code. Written in the same order as there, so the GPU rounds as the CPU does; a GPU test
// (kernel_probe.wgsl, crates/sph-wgpu/tests/passes.rs) evaluates both at many distances.
#import common

// Kernels::density: W(r) from r^2 (the caller has checked r^2 < h^2).
fn density_kernel(p: Params, r2: f32) -> f32 {
    if p.formulation == FORMULATION_CLASSIC {
        let d = p.h2 - r2;
        return p.density_coef * d * d * d;
    }
    let q = sqrt(r2) / p.h;
    let a = 1.0 - q;
    let a2 = a * a;
    return p.density_coef * a2 * a2 * (1.0 + 4.0 * q);
}

// Kernels::gradient_factor: g with -grad W(r) = g r, from |r| = len in (0, h).
fn gradient_factor(p: Params, len: f32) -> f32 {
    if p.formulation == FORMULATION_CLASSIC {
        let d = p.h - len;
        return p.gradient_coef * d * d / len;
    }
    let q = len / p.h;
    let w = 1.0 - q;
    return p.gradient_coef * w * w * w;
}

// Kernels::pressure_factor: the pair's pressure weight.
fn pressure_factor(p: Params, pi: f32, rhoi: f32, pj: f32, rhoj: f32) -> f32 {
    if p.formulation == FORMULATION_CLASSIC {
        return (pi + pj) / (2.0 * rhoi * rhoj);
    }
    return pi / (rhoi * rhoi) + pj / (rhoj * rhoj);
}

// Kernels::viscosity_factor: the pair's viscosity weight (h - |r|)/(rho_i rho_j).
fn viscosity_factor(p: Params, len: f32, rhoi: f32, rhoj: f32) -> f32 {
    return (p.h - len) / (rhoi * rhoj);
}
