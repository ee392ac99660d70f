//! GPU-free: every shader parses and validates with naga, and every Rust struct shared with
//! WGSL has the shader's size and member offsets (naga's layouter, as the GPU will see them).

use sph_wgpu::dfsph::{GpuDfsphControl, GpuDfsphParams, SOLVE_DENSITY, SOLVE_DIVERGENCE};
use sph_wgpu::layout::{
    GpuBody, GpuBoundaryParams, GpuBoundaryParticle, GpuLen, GpuTriangle, FORMULATION_CLASSIC,
    FORMULATION_CONSISTENT, MAX_GPU_BODIES, SORTED_VEC4_BYTES,
};
use sph_wgpu::pipelines::WORKGROUP;
use sph_wgpu::{shaders, GpuDiagnostics, GpuParams, GpuParticle};
use std::mem::size_of;

#[macro_use]
#[path = "../../../shaders/layout_check.rs"]
mod layout_check;

fn module(name: &str) -> naga::Module {
    layout_check::validated(name, shaders::source(name))
}

#[test]
fn every_shader_validates_and_imports_the_shared_file_once() {
    // hash, scan, scatter, reorder, ranges, density, forces, integrate, diagnostics, the
    // positions' read-back, the kernel probe of the GPU kernel test, and the boundary stages
    // (boundary_density, boundary_particle_density, boundary_forces, boundary_reaction,
    // keep_out, boundary_place, boundary_gather, boundary_volume).
    assert_eq!(shaders::SOLVER.len(), 19);
    for (name, src) in shaders::SOLVER {
        module(name);
        assert!(!src.contains("#import"), "{name}: unresolved import");
        assert_eq!(src.matches("---- begin common.wgsl").count(), 1, "{name}");
        assert!(src.contains("@compute"), "{name} has no entry point");
    }
}

fn check(shader: &str, wgsl: &str, rust_size: usize, rust: &[(&str, usize)]) {
    layout_check::check_layout(shader, &module(shader), wgsl, rust_size, rust);
}

#[test]
fn shared_structs_match_the_shaders() {
    let params = distinct!(GpuParams {
        box_min,
        h,
        box_max,
        h2,
        gravity,
        mass,
        grid_origin,
        cell,
        grid_dims,
        num_cells,
        num_particles,
        formulation,
        clamp_pressure,
        wall_correction,
        rest_density,
        stiffness,
        restitution,
        dt,
        density_coef,
        gradient_coef,
        viscosity_coef,
        half_dt,
        spacing,
        no_slip,
        energy_stiffness,
        grid_columns,
        grid_slab
    });
    let bytes = params.to_bytes();
    let fields = encoded!(params => box_min, h, box_max, h2, gravity, mass, grid_origin, cell,
        grid_dims, num_cells, num_particles, formulation, clamp_pressure, wall_correction,
        rest_density, stiffness, restitution, dt, density_coef, gradient_coef, viscosity_coef,
        half_dt, spacing, no_slip, energy_stiffness, grid_columns, grid_slab);
    let mut checked = 0;
    for (shader, _) in shaders::SOLVER {
        if shaders::source(shader).contains("var<uniform> params: Params") {
            let m = module(shader);
            layout_check::check_encoded(shader, &m, "Params", &bytes, fields);
            checked += 1;
        }
    }
    // All but the scan, whose uniform is its length.
    assert_eq!(
        checked,
        shaders::SOLVER.len() - 1,
        "the shaders that bind Params"
    );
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

#[test]
fn boundary_structs_and_constants_match_the_shaders() {
    for shader in ["boundary_density", "boundary_reaction", "boundary_place"] {
        check(
            shader,
            "BoundaryParticle",
            size_of::<GpuBoundaryParticle>(),
            fields!(GpuBoundaryParticle: pos, psi, vel, static_density, rest, density,
                pressure_force, pressure, friction_force, body),
        );
    }
    assert_eq!(size_of::<GpuBoundaryParticle>(), 80);
    for shader in ["keep_out", "boundary_place"] {
        check(
            shader,
            "Body",
            size_of::<GpuBody>(),
            fields!(GpuBody: rotation, translation, linear, omega, center, lo, hi, triangles),
        );
        check(
            shader,
            "BoundaryParams",
            size_of::<GpuBoundaryParams>(),
            fields!(GpuBoundaryParams: count, bodies, time, volume_scale, body),
        );
        layout_check::check_u32_constant(
            shader,
            &module(shader),
            "MAX_BODIES",
            MAX_GPU_BODIES as u32,
        );
    }
    check(
        "keep_out",
        "Triangle",
        size_of::<GpuTriangle>(),
        fields!(GpuTriangle: corner, face, edge, vertex),
    );
}

#[test]
fn dfsph_structs_and_constants_match_the_shaders() {
    let params = distinct!(GpuDfsphParams {
        capacity,
        num_partials,
        min_neighbours,
        divergence,
        min_iterations,
        max_iterations,
        divergence_tolerance,
        density_tolerance,
        divergence_warm_start,
        density_warm_start,
        cfl,
        dt_cap,
        dt_min,
        remaining,
        tiny,
        start
    });
    let bytes = params.to_bytes();
    let fields = encoded!(params => capacity, num_partials, min_neighbours, divergence,
        min_iterations, max_iterations, divergence_tolerance, density_tolerance,
        divergence_warm_start, density_warm_start, cfl, dt_cap, dt_min, remaining, tiny, start);
    assert_eq!(shaders::DFSPH.len(), 8);
    for (shader, _) in shaders::DFSPH {
        let m = module(shader);
        if shaders::source(shader).contains("var<uniform> dfsph: DfsphParams") {
            layout_check::check_encoded(shader, &m, "DfsphParams", &bytes, fields);
        }
        layout_check::check_u32_constant(shader, &m, "WG", WORKGROUP);
        layout_check::check_u32_constant(shader, &m, "SOLVE_DIVERGENCE", SOLVE_DIVERGENCE);
        layout_check::check_u32_constant(shader, &m, "SOLVE_DENSITY", SOLVE_DENSITY);
    }
    check(
        "dfsph_check",
        "Control",
        size_of::<GpuDfsphControl>(),
        fields!(GpuDfsphControl: dt, v_max, cfl_dt, going, iterations, error,
            divergence_iterations, divergence_error, density_iterations, density_error,
            diverged, max_pairs),
    );
}

#[test]
fn shared_constants_match_the_shaders() {
    for (shader, _) in shaders::SOLVER {
        let m = module(shader);
        layout_check::check_u32_constant(shader, &m, "WG", WORKGROUP);
        layout_check::check_u32_constant(
            shader,
            &m,
            "FORMULATION_CONSISTENT",
            FORMULATION_CONSISTENT,
        );
        layout_check::check_u32_constant(shader, &m, "FORMULATION_CLASSIC", FORMULATION_CLASSIC);
    }
    // The reduction's empty record starts its minimum at the largest finite f32.
    layout_check::check_f32_constant("diagnostics", &module("diagnostics"), "BIG", f32::MAX);
}

/// The split sorted copy: each shader that binds `sorted_pos` or `sorted_vel` sees an array of
/// `vec4<f32>` of the stride `Buffers` sizes them by, and `GpuParticle::to_sorted` /
/// `from_sorted` (the tests' read-back) put each field in the lane the shaders use.
#[test]
fn the_split_sorted_copy_matches_the_shaders() {
    let mut binders = Vec::new();
    for (shader, _) in shaders::SOLVER {
        let m = module(shader);
        let pos = layout_check::check_vec4_array(shader, &m, "sorted_pos", SORTED_VEC4_BYTES);
        let vel = layout_check::check_vec4_array(shader, &m, "sorted_vel", SORTED_VEC4_BYTES);
        if pos || vel {
            binders.push(*shader);
        }
    }
    binders.sort_unstable();
    assert_eq!(
        binders,
        [
            "boundary_density",
            "boundary_particle_density",
            "boundary_reaction",
            "density",
            "forces",
            "reorder"
        ]
    );
    assert_eq!(SORTED_VEC4_BYTES as usize, size_of::<[f32; 4]>());
    // An id with the bits of a denormal, a NaN and an infinity all survive the lane.
    for id in [3u32, 0x7fc0_0001, 0x7f80_0000, u32::MAX] {
        let q = GpuParticle {
            pos: [1.0, 2.0, 3.0],
            id,
            vel: [4.0, 5.0, 6.0],
            density: 7.0,
            acc: [8.0, 9.0, 10.0],
            pressure: 11.0,
        };
        let (pos, vel) = q.to_sorted();
        assert_eq!(pos, [1.0, 2.0, 3.0, 7.0]);
        assert_eq!(&vel[..3], &[4.0, 5.0, 6.0]);
        let back = GpuParticle::from_sorted(pos, vel);
        let expect = GpuParticle {
            acc: [0.0; 3],
            pressure: 0.0,
            ..q
        };
        assert_eq!(bytemuck::bytes_of(&back), bytemuck::bytes_of(&expect));
    }
}

#[test]
#[should_panic(expected = "const WG is 256, its Rust twin is 128")]
fn a_constant_that_differs_fails_naming_both_values() {
    layout_check::check_u32_constant("hash", &module("hash"), "WG", 128);
}
