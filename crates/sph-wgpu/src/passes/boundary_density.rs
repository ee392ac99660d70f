//! The obstacles' share of the fluid's density and the `near` flag (`shaders/boundary_density.wgsl`;
//! CPU twin `sph_core::reference::boundary::boundary_density`). In place on the sorted
//! copy's densities (`sorted_pos`), after density. Over the fluid particles.

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

pub(crate) struct BoundaryDensity;

impl BoundaryDispatch for BoundaryDensity {
    const NAME: &'static str = "boundary_density";

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        vec![
            (0, &f.params),
            (1, &f.sorted_pos),
            (4, &b.near),
            (5, &b.cells),
            (6, &b.particles),
        ]
    }

    fn groups(fluid: &Dispatches, _: &BoundaryBuffers) -> [u32; 3] {
        fluid.particles
    }
}
