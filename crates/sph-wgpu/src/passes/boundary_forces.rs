//! The obstacles' pressure and friction accelerations on the fluid (`shaders/boundary_forces.wgsl`;
//! CPU twin `sph_core::reference::boundary::boundary_forces`), added to the state buffer's
//! accelerations after forces. Over the fluid particles.

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

pub(crate) struct BoundaryForces;

impl BoundaryDispatch for BoundaryForces {
    const NAME: &'static str = "boundary_forces";

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        vec![
            (0, &f.params),
            (4, &f.particles),
            (5, &b.cells),
            (6, &b.particles),
        ]
    }

    fn groups(fluid: &Dispatches, _: &BoundaryBuffers) -> [u32; 3] {
        fluid.particles
    }
}
