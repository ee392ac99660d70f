//! GPU-free: the render shaders parse and validate with naga, take the particle struct from the
//! shared file (not a copy), the uniform block encase writes has the shader's size and offsets,
//! and the constants the shaders share with Rust have one value.

use encase::ShaderSize;
use glam::Mat4;
use sph_viewer::renderer::{BOX_LINE_VERTICES, QUAD_VERTICES};
use sph_viewer::{shaders, ColorMode, ViewUniforms};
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

impl layout_check::Distinct for Mat4 {
    fn distinct(counter: &mut u32) -> Self {
        Mat4::from_cols_array(&std::array::from_fn(|_| f32::distinct(counter)))
    }
}

#[test]
fn view_uniforms_match_the_shader_block() {
    let block = distinct!(ViewUniforms {
        view,
        proj,
        box_min,
        radius,
        box_max,
        color_mode,
        light_dir,
        speed_max,
        rest_density,
        density_range
    });
    let bytes = block.to_bytes();
    assert_eq!(bytes.len() as u64, ViewUniforms::SHADER_SIZE.get());
    let fields = encoded!(block => view, proj, box_min, radius, box_max, color_mode, light_dir,
        speed_max, rest_density, density_range);
    // Every render shader reads the block.
    for (shader, _) in shaders::ALL {
        layout_check::check_encoded(shader, &module(shader), "View", &bytes, fields);
    }
}

#[test]
fn constants_shared_with_rust_match() {
    for (shader, _) in shaders::ALL {
        let m = module(shader);
        for (name, mode) in [
            ("COLOR_BY_SPEED", ColorMode::Speed),
            ("COLOR_BY_DENSITY", ColorMode::Density),
        ] {
            layout_check::check_u32_constant(shader, &m, name, mode.shader_value());
        }
    }
    let particles = module("render_particles");
    layout_check::check_u32_constant(
        "render_particles",
        &particles,
        "QUAD_VERTICES",
        QUAD_VERTICES,
    );
    let wireframe = module("render_box");
    layout_check::check_u32_constant(
        "render_box",
        &wireframe,
        "BOX_LINE_VERTICES",
        BOX_LINE_VERTICES,
    );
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

#[test]
fn the_obstacle_shader_reads_the_body_layout() {
    use sph_viewer::obstacles::BodyDraw;
    check(
        "render_obstacles",
        "Body",
        size_of::<BodyDraw>(),
        fields!(BodyDraw: model, color),
    );
}

#[test]
fn the_early_depth_particle_shader_validates_with_conservative_depth() {
    let src = sph_viewer::renderer::early_depth_source(shaders::source("render_particles"));
    let m =
        naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    // Without the capability the mark is refused: the plain file stays the portable one.
    assert!(naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default()
    )
    .validate(&m)
    .is_err());
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::EARLY_DEPTH_TEST,
    )
    .validate(&m)
    .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    let fs = m.entry_points.iter().find(|e| e.name == "fs_main").unwrap();
    assert_eq!(
        fs.early_depth_test,
        Some(naga::EarlyDepthTest::Allow {
            conservative: naga::ConservativeDepth::GreaterEqual
        })
    );
    let vs = m.entry_points.iter().find(|e| e.name == "vs_main").unwrap();
    assert_eq!(vs.early_depth_test, None);
}
