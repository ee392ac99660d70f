//! The obstacles' keep-out after the drift (`shaders/keep_out.wgsl`; CPU twin
//! `sph_core::reference::boundary::keep_out`, which asks parry3d where the shader searches the
//! body's triangles). Over the fluid particles, in place on the state buffer; reads the
//! boundary's uniform slot of its substep.

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

pub(crate) struct KeepOut;

impl BoundaryDispatch for KeepOut {
    const NAME: &'static str = "keep_out";
    const POSED: bool = true;

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        vec![
            (0, &f.params),
            (1, &f.particles),
            (4, &b.near),
            (8, &b.triangles),
            (9, &b.kept),
        ]
    }

    fn groups(fluid: &Dispatches, _: &BoundaryBuffers) -> [u32; 3] {
        fluid.particles
    }
}
