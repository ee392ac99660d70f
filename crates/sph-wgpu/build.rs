//! Resolves the `#import`s of the WGSL passes and validates them with naga at build time
//! (`shaders/build_shaders.rs`, shared with sph-viewer), so that a bad shader fails
//! `cargo build` on a machine without a GPU.

/// The passes, in the order `src/shaders.rs` lists them.
const PASSES: [&str; 9] = [
    "hash",
    "scan",
    "scatter",
    "reorder",
    "ranges",
    "density",
    "forces",
    "integrate",
    "diagnostics",
];

/// The surface reconstruction's passes (`src/surface/`), in the order of `shaders::SURFACE`.
const SURFACE_PASSES: [&str; 5] = [
    "surface_bounds",
    "surface_bricks",
    "surface_field",
    "surface_cells",
    "surface_emit",
];

include!("../../shaders/build_shaders.rs");

fn main() {
    let all: Vec<&str> = PASSES.into_iter().chain(SURFACE_PASSES).collect();
    build_shaders(&all);
}
