//! The CPU reference solver: exactly the method of SPEC.md, in f32, parallel (rayon) and
//! deterministic (every pass is a gather: the same input gives bitwise the same output).
//!
//! Each GPU stage (`shaders/<stage>.wgsl`, `sph_wgpu`'s `passes/<stage>.rs`) has its CPU twin
//! here, a free function of the same name over the same buffers (slices), so a stage can run
//! on the CPU between GPU stages in a test. One step, in the order the GPU stages follow:
//! 1. [`integrate`](mod@integrate): leapfrog kick and drift, v^{n+½} = v^{n−½} + a^n Δt,
//!    x^{n+1} = x^n + v^{n+½} Δt, then the walls;
//! 2. [`hash`](mod@hash) (with the per-cell counts), [`scan`](mod@scan) (each cell's first slot), [`scatter`](mod@scatter)
//!    (the stable sorted order), [`reorder`](mod@reorder), [`ranges`](mod@ranges) (each cell's end): particles sorted
//!    by cell (the sorted order is kept as the storage order);
//! 3. [`density`](mod@density): ρ, p = k(ρ − ρ0) (clamped at 0 unless disabled), neighbour counts;
//! 4. [`forces`](mod@forces): a = g + pressure + viscosity (+ the wall terms).
//!
//! [`constants`] holds the per-run values they share, [`walls`] the mirrors of the box,
//! [`mod@boundary`] the boundary particles of mesh obstacles (Akinci et al. 2012), whose density
//! and force terms join steps 3 and 4 when a scene has obstacles.
//!
//! The divergence-free solver [`DfsphSolver`] ([`mod@dfsph`]) shares the sort twins and adds
//! its own: [`dfsph_pairs`](mod@dfsph_pairs), [`dfsph_factor`](mod@dfsph_factor),
//! [`dfsph_rate`](mod@dfsph_rate), [`dfsph_kick`](mod@dfsph_kick) and the reductions of
//! [`dfsph_reduce`](mod@dfsph_reduce).

pub mod boundary;
pub mod constants;
pub mod density;
pub mod dfsph;
pub mod dfsph_boundary;
pub mod dfsph_factor;
pub mod dfsph_kick;
pub mod dfsph_pairs;
pub mod dfsph_rate;
pub mod dfsph_reduce;
pub mod forces;
pub mod hash;
pub mod integrate;
pub mod ranges;
pub mod reorder;
pub mod scan;
pub mod scatter;
mod solver;
pub mod walls;

pub use boundary::{
    boundary_density, boundary_forces, boundary_reaction, keep_out, BodyForce, Boundary,
};
pub use constants::Constants;
pub use density::density;
pub use dfsph::{
    dt_cap, frame_dt, surface_threshold, DfsphError, DfsphPassTimes, DfsphSolver, DfsphStep,
    DfsphTotals,
};
pub use dfsph_factor::dfsph_factor;
pub use dfsph_kick::dfsph_kick;
pub use dfsph_pairs::{dfsph_forces, dfsph_pairs, BoundaryPair, Pair, Pairs};
pub use dfsph_rate::{dfsph_rate, Solve};
pub use forces::forces;
pub use hash::hash;
pub use integrate::{integrate, integrate_one};
pub use ranges::ranges;
pub use reorder::reorder;
pub use scan::scan;
pub use scatter::scatter;
pub use solver::{CpuPassTimes, CpuSolver, ParticleSnapshot, RawState};

/// Particles below this many per rayon task are not split further.
pub(crate) const MIN_CHUNK: usize = 256;

/// The sort of the solver's step from cell hashes, as the GPU runs it: per-cell counts, scan,
/// scatter, ranges. `index.order` is the stable counting sort (ties keep index order);
/// `counts` is the per-cell histogram's storage, kept by the caller across steps.
pub fn sort(
    hashes: &[u32],
    num_cells: usize,
    index: &mut crate::grid::CellIndex,
    counts: &mut Vec<u32>,
) {
    hash::count(hashes, num_cells, counts);
    scan(counts, &mut index.cell_start);
    scatter(hashes, &index.cell_start, &mut index.order);
    ranges(&index.cell_start, counts, &mut index.cell_end);
}

/// The CPU the reference solver runs on: its model (from /proc/cpuinfo where there is one)
/// and rayon's thread count, as `sph` and the Python module name the CPU "adapter".
pub fn describe_cpu() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .filter(|m| !m.is_empty())
        .unwrap_or_else(|| format!("{} CPU", std::env::consts::ARCH));
    let threads = rayon::current_num_threads();
    format!(
        "{model}, {threads} thread{}",
        if threads == 1 { "" } else { "s" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::CellIndex;

    #[test]
    fn counting_sort_is_stable_and_ranges_are_exact() {
        let hashes = [5u32, 1, 5, 0, 3, 1, 5, 7];
        let mut idx = CellIndex::default();
        sort(&hashes, 8, &mut idx, &mut Vec::new());
        assert_eq!(idx.order, vec![3, 1, 5, 4, 0, 2, 6, 7]);
        assert_eq!(idx.cell_start, vec![0, 1, 3, 3, 4, 4, 7, 7]);
        assert_eq!(idx.cell_end, vec![1, 3, 3, 4, 4, 7, 7, 8]);
    }
}
