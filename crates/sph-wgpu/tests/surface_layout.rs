//! GPU-free: the surface shaders validate, the Rust structs they share (`GpuSurfaceParams`,
//! `GpuTables`, `GpuFastCaps`) have the WGSL sizes and member offsets (naga's layouter), and the constants
//! they share (`WG`, `BRICK`, `BRICK_POINTS`, `NONE`, the point info's bits) the Rust values.

use sph_core::surface::bricks::NO_SLOT;
use sph_core::surface::cells::{POINT_CASE_MASK, POINT_EDGES};
use sph_core::surface::tables::{EDGE_KEYS, TRIANGLES};
use sph_core::surface::Ellipsoid;
use sph_wgpu::layout::GpuLen;
use sph_wgpu::pipelines::WORKGROUP;
use sph_wgpu::shaders;
use sph_wgpu::surface::{
    fixed_point_scale, GpuAnisoParams, GpuFastCaps, GpuSurfaceParams, GpuTables, BRICK,
    BRICK_POINTS, FIELD_HEADROOM,
};
use std::mem::size_of;

#[macro_use]
#[path = "../../../shaders/layout_check.rs"]
mod layout_check;

use layout_check::check_u32_constant;

fn module(name: &str) -> naga::Module {
    layout_check::validated(name, shaders::source(name))
}

fn check(shader: &str, wgsl: &str, rust_size: usize, rust: &[(&str, usize)]) {
    layout_check::check_layout(shader, &module(shader), wgsl, rust_size, rust);
}

#[test]
fn surface_shaders_validate_and_share_their_structs() {
    assert_eq!(shaders::SURFACE.len(), 9);
    let params = fields!(GpuSurfaceParams: origin, cell, dims, num_particles, bricks, stride,
        radius, inv_cell, inv_radius, iso, to_fixed, from_fixed, num_active, num_bricks,
        splat_planes, own_first, own_slots, bound_first, bound_slots, own_bz_lo, own_bz_hi,
        vertex_offset, triangle_offset, reach);
    for (name, src) in shaders::SURFACE {
        let m = module(name);
        assert!(!src.contains("#import"), "{name}: unresolved import");
        assert_eq!(src.matches("---- begin surface.wgsl").count(), 1, "{name}");
        check(name, "SurfaceParams", size_of::<GpuSurfaceParams>(), params);
        // The constants the passes share with the Rust that sizes their dispatches and
        // buffers, and with the CPU twins.
        check_u32_constant(name, &m, "WG", WORKGROUP);
        check_u32_constant(name, &m, "BRICK", BRICK);
        check_u32_constant(name, &m, "BRICK_POINTS", BRICK_POINTS);
        check_u32_constant(name, &m, "NONE", NO_SLOT);
    }
    // The anisotropic kernel's ellipsoids (sph-core's) and its parameter block.
    let ellipsoid = fields!(Ellipsoid: centre, amplitude, matrix, reach, particle);
    let aniso = fields!(GpuAnisoParams: cell_origin, cell_inv, cell_dims, num_cells, radius2,
        inv_bulk, smoothing, max_ratio, isolated, max_stretch, min_neighbours, keep_floor,
        keep_radius, keep_inv2);
    for name in [
        "surface_neighbours",
        "surface_ellipsoids",
        "surface_keep",
        "surface_field",
    ] {
        check(name, "Ellipsoid", size_of::<Ellipsoid>(), ellipsoid);
        check(name, "AnisoParams", size_of::<GpuAnisoParams>(), aniso);
    }
    let tables = fields!(GpuTables: cases, edges, corners);
    for name in ["surface_cells", "surface_emit"] {
        check(name, "Tables", size_of::<GpuTables>(), tables);
        let m = module(name);
        check_u32_constant(name, &m, "POINT_EDGES", POINT_EDGES);
        check_u32_constant(name, &m, "POINT_CASE_MASK", POINT_CASE_MASK);
    }
    // The one-submission path's capacities.
    check(
        "surface_args",
        "FastCaps",
        size_of::<GpuFastCaps>(),
        fields!(GpuFastCaps: slots, vertices, triangles, max_groups),
    );
    // The scan the surface reuses keeps its uniform.
    check(
        "scan",
        "ScanParams",
        size_of::<GpuLen>(),
        fields!(GpuLen: len),
    );
}

#[test]
fn packed_tables_unpack_to_the_cpu_tables() {
    let t = GpuTables::new();
    for (case, row) in TRIANGLES.iter().enumerate() {
        let [lo, hi, count, _] = t.cases[case];
        let edges: Vec<i8> = (0..16)
            .map(|k| {
                let w = if k < 8 { lo } else { hi };
                let e = (w >> (4 * (k % 8))) & 15;
                if e == 15 {
                    -1
                } else {
                    e as i8
                }
            })
            .collect();
        assert_eq!(&edges[..], &row[..], "case {case}");
        assert_eq!(
            count as usize * 3,
            row.iter().take_while(|&&e| e >= 0).count()
        );
    }
    for (e, (off, axis)) in EDGE_KEYS.iter().enumerate() {
        assert_eq!(t.edges[e], [off[0], off[1], off[2], *axis as u32]);
    }
}

#[test]
fn fixed_point_scale_is_a_power_of_two_with_the_headroom() {
    for plateau in [1.0f32, 11.6, 100.0, 3064.0] {
        let s = fixed_point_scale(plateau);
        assert_eq!(s.log2().fract(), 0.0, "{s}");
        let top = FIELD_HEADROOM as f64 * plateau as f64 * s as f64;
        assert!(
            top <= 4294967296.0 && top > 2147483648.0,
            "{plateau}: {top}"
        );
    }
}
