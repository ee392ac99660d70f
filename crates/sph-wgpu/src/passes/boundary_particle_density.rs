//! Each boundary particle's density and pressure from the fluid around it
//! (`shaders/boundary_particle_density.wgsl`; CPU twin
//! `sph_core::reference::boundary::boundary_particle_density`). Over the boundary particles.

use super::boundary::BoundaryDispatch;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

pub(crate) struct BoundaryParticleDensity;

impl BoundaryDispatch for BoundaryParticleDensity {
    const NAME: &'static str = "boundary_particle_density";

    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)> {
        vec![
            (0, &f.params),
            (1, &f.sorted_pos),
            (2, &f.cell_start),
            (6, &b.particles),
        ]
    }

    fn groups(_: &Dispatches, b: &BoundaryBuffers) -> [u32; 3] {
        b.sizes.particles
    }
}
