//! The WGSL sources of the passes, with their `#import`s resolved and validated by naga in
//! `build.rs`, which finds them in `shaders/` by name (no list): `SOLVER` holds the solver's
//! stages and the diagnostics, `SURFACE` the mesher's (`surface_*`), `ALL` both, and
//! `source(name)` finds one.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
