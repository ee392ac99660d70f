//! The WGSL sources of the renderer (`shaders/render_*.wgsl`, found by name in `build.rs`, no
//! list), with their `#import`s resolved and validated by naga there: `ALL`, and `source(name)`.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
