//! GPU-free: every shader parses and validates with naga, and every Rust struct shared with
//! WGSL has the shader's size and member offsets (naga's layouter, as the GPU will see them).

use sph_wgpu::layout::GpuLen;
use sph_wgpu::{shaders, GpuDiagnostics, GpuParams, GpuParticle};
use std::mem::{offset_of, size_of};

fn module(name: &str) -> naga::Module {
    let src = shaders::source(name);
    let m = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}.wgsl: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&m)
    .unwrap_or_else(|e| panic!("{name}.wgsl: {}", e.emit_to_string(src)));
    m
}

#[test]
fn every_shader_validates_and_imports_the_shared_file_once() {
    assert_eq!(shaders::ALL.len(), 9);
    for (name, src) in shaders::ALL {
        module(name);
        assert!(!src.contains("#import"), "{name}: unresolved import");
        assert_eq!(src.matches("---- begin common.wgsl").count(), 1, "{name}");
        assert!(src.contains("@compute"), "{name} has no entry point");
    }
}

/// (size, [(member, offset)]) of a WGSL struct.
fn wgsl_layout(m: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(m.to_ctx()).unwrap();
    let (handle, ty) = m
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name}"));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct")
    };
    assert_eq!(layouter[handle].size, *span);
    (
        *span,
        members
            .iter()
            .map(|mb| (mb.name.clone().unwrap(), mb.offset))
            .collect(),
    )
}

/// Checks a Rust struct against a WGSL one: same size, and each named Rust field at the
/// offset of the WGSL member of the same name; every WGSL member but padding is named.
fn check(shader: &str, wgsl: &str, rust_size: usize, rust: &[(&str, usize)]) {
    let (size, members) = wgsl_layout(&module(shader), wgsl);
    assert_eq!(size as usize, rust_size, "size of {wgsl}");
    for (name, off) in &members {
        if name.starts_with("_pad") {
            continue;
        }
        let r = rust
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{wgsl}.{name} has no Rust twin"));
        assert_eq!(r.1, *off as usize, "offset of {wgsl}.{name}");
    }
    for (name, _) in rust {
        assert!(
            members.iter().any(|(m, _)| m == name),
            "Rust field {name} is not in {wgsl}"
        );
    }
}

macro_rules! fields {
    ($t:ty: $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
}

#[test]
fn shared_structs_match_the_shaders() {
    let params = fields!(GpuParams: box_min, h, box_max, h2, gravity, mass, grid_origin, cell,
        grid_dims, num_cells, num_particles, formulation, clamp_pressure, wall_correction,
        rest_density, stiffness, restitution, dt, density_coef, gradient_coef, viscosity_coef,
        half_dt, spacing, no_slip, energy_stiffness);
    for (shader, _) in shaders::ALL {
        if shaders::source(shader).contains("var<uniform> params: Params") {
            check(shader, "Params", size_of::<GpuParams>(), params);
        }
    }
    check(
        "forces",
        "Particle",
        size_of::<GpuParticle>(),
        fields!(GpuParticle: pos, id, vel, density, acc, pressure),
    );
    assert_eq!(size_of::<GpuParticle>(), 48);
    check(
        "diagnostics",
        "Diag",
        size_of::<GpuDiagnostics>(),
        fields!(GpuDiagnostics: kinetic, potential, internal, momentum_scale, momentum, v_max,
            angular, density_min, density_max, density_sum, outside_box, on_wall, non_finite,
            out_of_grid, finite, bad_id),
    );
    check(
        "scan",
        "ScanParams",
        size_of::<GpuLen>(),
        fields!(GpuLen: len),
    );
    check(
        "diagnostics",
        "DiagParams",
        size_of::<GpuLen>(),
        fields!(GpuLen: len),
    );
}
