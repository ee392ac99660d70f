//! GPU-free: the render shaders parse and validate with naga, take the particle struct from the
//! shared file (not a copy), and the Rust uniform block has the shader's size and offsets.

use sph_viewer::{shaders, ViewUniforms};
use sph_wgpu::GpuParticle;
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
fn render_shaders_validate_and_import_the_shared_files() {
    for (name, src) in shaders::ALL {
        let m = module(name);
        assert!(!src.contains("#import"), "{name}: unresolved import");
        assert_eq!(src.matches("---- begin view.wgsl").count(), 1, "{name}");
        for (entry, stage) in [
            ("vs_main", naga::ShaderStage::Vertex),
            ("fs_main", naga::ShaderStage::Fragment),
        ] {
            assert!(
                m.entry_points
                    .iter()
                    .any(|e| e.name == entry && e.stage == stage),
                "{name}: no {entry}"
            );
        }
    }
    let particles = shaders::source("render_particles");
    assert_eq!(particles.matches("---- begin common.wgsl").count(), 1);
    // The particle struct comes only from the shared file.
    assert_eq!(particles.matches("struct Particle {").count(), 1);
    let shared = include_str!("../../../shaders/shared/common.wgsl");
    assert!(particles.contains(shared.trim_end()));
}

/// (size, [(member, offset)]) of a WGSL struct as naga lays it out.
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
fn view_uniforms_match_the_shader_block() {
    for shader in ["render_particles", "render_box"] {
        check(
            shader,
            "View",
            size_of::<ViewUniforms>(),
            fields!(ViewUniforms: view, proj, box_min, radius, box_max, color_mode, light_dir,
                speed_max, rest_density, density_range),
        );
    }
}

#[test]
fn the_particle_shader_reads_the_simulation_layout() {
    check(
        "render_particles",
        "Particle",
        size_of::<GpuParticle>(),
        fields!(GpuParticle: pos, id, vel, density, acc, pressure),
    );
}
