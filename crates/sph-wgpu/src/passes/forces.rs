//! Accelerations of every sorted particle (`shaders/forces.wgsl`; CPU twin
//! `sph_core::reference::forces`), written with the rest of the particle to the state buffer,
//! so a step ends in sorted order. Reads the candidates' positions and densities
//! (`sorted_pos`) and velocities (`sorted_vel`, with the particle's own id). Over the
//! particles.

use super::{neighbour_search, SingleDispatch};
use crate::simulation::{Buffers, Dispatches};

pub(crate) struct Forces;

impl SingleDispatch for Forces {
    const NAME: &'static str = "forces";

    fn bindings(b: &Buffers) -> Vec<(u32, &wgpu::Buffer)> {
        let mut bindings = neighbour_search(b, &b.particles);
        bindings.push((3, &b.sorted_vel));
        bindings
    }

    fn groups(sizes: &Dispatches) -> [u32; 3] {
        sizes.particles
    }
}
