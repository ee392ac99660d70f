//! Ψ_b of every boundary particle from its boundary neighbours (`shaders/boundary_volume.wgsl`;
//! CPU twin `sph_core::reference::boundary::boundary_volume`), after a placement where a
//! moving body shares the scene with another. Over the boundary particles, in place.

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

pub(crate) struct BoundaryVolume;

impl BoundaryDispatch for BoundaryVolume {
    const NAME: &'static str = "boundary_volume";
    const POSED: bool = true;

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        vec![(0, &f.params), (5, &b.cells), (6, &b.particles)]
    }

    fn groups(_: &Dispatches, b: &BoundaryBuffers) -> [u32; 3] {
        b.sizes.particles
    }
}
