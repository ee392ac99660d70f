//! GPU-free: the render shaders parse and validate with naga, take the particle struct from the
//! shared file (not a copy), and the Rust uniform block has the shader's size and offsets.

use sph_viewer::{shaders, ViewUniforms};
use sph_wgpu::GpuParticle;
use std::mem::size_of;

#[macro_use]
#[path = "../../../shaders/layout_check.rs"]
mod layout_check;

fn module(name: &str) -> naga::Module {
    layout_check::validated(name, shaders::source(name))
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

fn check(shader: &str, wgsl: &str, rust_size: usize, rust: &[(&str, usize)]) {
    layout_check::check_layout(shader, &module(shader), wgsl, rust_size, rust);
}

#[test]
fn view_uniforms_match_the_shader_block() {
    for shader in ["render_particles", "render_box", "render_surface"] {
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
