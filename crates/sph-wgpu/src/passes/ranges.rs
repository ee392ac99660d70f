//! Each cell's end, start + count (`shaders/ranges.wgsl`; CPU twin
//! `sph_core::reference::ranges`). Over the cells.

use super::SingleDispatch;
use crate::simulation::{Buffers, Dispatches};

pub(crate) struct Ranges;

impl SingleDispatch for Ranges {
    const NAME: &'static str = "ranges";

    fn bindings(b: &Buffers) -> Vec<(u32, &wgpu::Buffer)> {
        vec![
            (0, &b.params),
            (1, &b.cell_start),
            (2, &b.counts),
            (3, &b.cell_end),
        ]
    }

    fn groups(sizes: &Dispatches) -> [u32; 3] {
        sizes.cells
    }
}
