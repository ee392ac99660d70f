//! Resolves the `#import`s of the render shaders (`shaders/render_*.wgsl`) and validates them
//! with naga at build time (`shaders/build_shaders.rs`, shared with sph-wgpu), so that a bad
//! shader fails `cargo build` without a GPU.

include!("../../shaders/build_shaders.rs");

fn main() {
    build_shaders(&|name| name.starts_with("render_"), &[]);
}
