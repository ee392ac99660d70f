//! Density, pressure and neighbour count of every sorted particle over the 27 cells around it,
//! mirror ghosts included (`shaders/density.wgsl`; CPU twin `sph_core::reference::density`).
//! In place on the sorted copy's `sorted_pos` (its w is the density; the pressure is derived
//! where read). Over the particles.

use super::{neighbour_search, SingleDispatch};
use crate::simulation::{Buffers, Dispatches};

pub(crate) struct Density;

impl SingleDispatch for Density {
    const NAME: &'static str = "density";

    fn bindings(b: &Buffers) -> Vec<(u32, &wgpu::Buffer)> {
        neighbour_search(b, &b.neighbours)
    }

    fn groups(sizes: &Dispatches) -> [u32; 3] {
        sizes.particles
    }
}
