//! Gathers the particles into sorted order, `sorted[k] = particles[order[k]]`
//! (`shaders/reorder.wgsl`; CPU twin `sph_core::reference::reorder`). Over the particles.

use super::SingleDispatch;
use crate::simulation::{Buffers, Dispatches};

pub(crate) struct Reorder;

impl SingleDispatch for Reorder {
    const NAME: &'static str = "reorder";

    fn bindings(b: &Buffers) -> Vec<(u32, &wgpu::Buffer)> {
        vec![
            (0, &b.params),
            (1, &b.order),
            (2, &b.particles),
            (3, &b.sorted),
        ]
    }

    fn groups(sizes: &Dispatches) -> [u32; 3] {
        sizes.particles
    }
}
