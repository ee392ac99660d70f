//! The fluid's pressure and friction force on each boundary particle
//! (`shaders/boundary_reaction.wgsl`; CPU twin
//! `sph_core::reference::boundary::boundary_reaction`); `Simulation::obstacle_forces` sums
//! them per body. Over the boundary particles.

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

pub(crate) struct BoundaryReaction;

impl BoundaryDispatch for BoundaryReaction {
    const NAME: &'static str = "boundary_reaction";

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        vec![
            (0, &f.params),
            (1, &f.sorted_pos),
            (2, &f.cell_start),
            (3, &f.sorted_vel),
            (6, &b.particles),
        ]
    }

    fn groups(_: &Dispatches, b: &BoundaryBuffers) -> [u32; 3] {
        b.sizes.particles
    }
}
