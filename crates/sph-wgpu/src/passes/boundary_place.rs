//! Moving bodies' boundary particles placed at the substep's pose, copied to `next` and their
//! proxies (`shaders/boundary_place.wgsl`; CPU twin the placement of
//! `sph_core::reference::Boundary::move_to`). Over the boundary particles; the fluid's hash,
//! scan and scatter then sort the proxies, and `boundary_gather` gathers.

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

pub(crate) struct BoundaryPlace;

impl BoundaryDispatch for BoundaryPlace {
    const NAME: &'static str = "boundary_place";
    const POSED: bool = true;

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        let proxy = b.sort.as_ref().map_or(&f.particles, |s| &s.particles);
        vec![(1, proxy), (6, &b.particles), (8, &b.next)]
    }

    fn groups(_: &Dispatches, b: &BoundaryBuffers) -> [u32; 3] {
        b.sizes.particles
    }
}
