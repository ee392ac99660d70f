//! The moving bodies' placed boundary particles gathered into their new cell order, and each
//! bucket's packed range (`shaders/boundary_gather.wgsl`, entry points `gather` and
//! `cells_of`; CPU twins `sph_core::reference::{reorder, ranges}` as `Boundary::move_to`
//! runs them).

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

/// The sort's buffers (the proxies' own set; the fluid's for a static scene, which never
/// records this stage).
fn sort<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> &'a Buffers {
    b.sort.as_ref().unwrap_or(f)
}

pub(crate) struct BoundaryGather;

impl BoundaryDispatch for BoundaryGather {
    const NAME: &'static str = "boundary_gather";
    const ENTRY: &'static str = "gather";

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        vec![(1, &sort(f, b).order), (6, &b.particles), (8, &b.next)]
    }

    fn groups(_: &Dispatches, b: &BoundaryBuffers) -> [u32; 3] {
        b.sizes.particles
    }
}

pub(crate) struct BoundaryCells;

impl BoundaryDispatch for BoundaryCells {
    const NAME: &'static str = "boundary_gather";
    const ENTRY: &'static str = "cells_of";

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        let s = sort(f, b);
        vec![
            (0, &f.params),
            (2, &s.cell_start),
            (10, &b.cells),
            (11, &s.counts),
        ]
    }

    fn groups(fluid: &Dispatches, _: &BoundaryBuffers) -> [u32; 3] {
        fluid.cells
    }
}
