//! The device limits a scene must fit, checked before any buffer is made, and the dispatch
//! sizes that follow from them.

use crate::error::GpuError;
use crate::layout::GpuParticle;
use crate::pipelines::{split_groups, WORKGROUP};
use sph_core::grid::Grid;

/// The sizes of one scene: its counts and the workgroups of a pass over each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Dispatches {
    /// Particles.
    pub len: u32,
    /// Grid cells.
    pub num_cells: u32,
    /// Workgroups of a pass over the particles.
    pub particles: [u32; 3],
    /// Workgroups of a pass over the cells.
    pub cells: [u32; 3],
    /// Workgroups of the diagnostics' `partials`.
    pub diagnostics: [u32; 3],
}

impl Dispatches {
    /// Checks that `n` particles on `grid` fit the device: the cell hash in u32, every buffer
    /// within the binding and buffer limits, every dispatch within the workgroup limits.
    pub fn check(limits: &wgpu::Limits, grid: &Grid, n: u32) -> Result<Self, GpuError> {
        let cells = grid.num_cells();
        if cells > u32::MAX as usize / 2 {
            return Err(GpuError::TooLarge {
                what: format!("a grid of {cells} cells"),
                needed: cells as u64,
                limit: u32::MAX as u64 / 2,
                limit_name: "u32 cell hash",
            });
        }
        let num_cells = cells as u32;
        let particle_bytes = n as u64 * std::mem::size_of::<GpuParticle>() as u64;
        check_binding(limits, &format!("{n} particles"), particle_bytes)?;
        check_binding(
            limits,
            &format!("a grid of {num_cells} cells"),
            4 * cells as u64,
        )?;
        Ok(Self {
            len: n,
            num_cells,
            particles: groups_for(limits, "a particle pass", n)?,
            cells: groups_for(limits, "a cell pass", num_cells)?,
            diagnostics: groups_for(limits, "the diagnostics", n)?,
        })
    }
}

pub(crate) fn check_binding(limits: &wgpu::Limits, what: &str, bytes: u64) -> Result<(), GpuError> {
    for (limit, name) in [
        (
            limits.max_storage_buffer_binding_size,
            "max_storage_buffer_binding_size",
        ),
        (limits.max_buffer_size, "max_buffer_size"),
    ] {
        if bytes > limit {
            return Err(GpuError::TooLarge {
                what: what.to_owned(),
                needed: bytes,
                limit,
                limit_name: name,
            });
        }
    }
    Ok(())
}

fn groups_for(limits: &wgpu::Limits, what: &str, items: u32) -> Result<[u32; 3], GpuError> {
    let max = limits.max_compute_workgroups_per_dimension;
    let groups = items.div_ceil(WORKGROUP);
    split_groups(groups, max).ok_or_else(|| GpuError::TooLarge {
        what: format!("{what} ({items} invocations)"),
        needed: groups as u64,
        limit: max as u64 * max as u64,
        limit_name: "max_compute_workgroups_per_dimension²",
    })
}
