//! Resolves the `#import`s of the render shaders and validates them with naga at build time
//! (`shaders/build_shaders.rs`, shared with sph-wgpu), so that a bad shader fails
//! `cargo build` without a GPU.

/// The render shaders, as `src/shaders.rs` lists them.
const SHADERS: [&str; 3] = ["render_particles", "render_box", "render_surface"];

include!("../../shaders/build_shaders.rs");

fn main() {
    build_shaders(&SHADERS);
}
