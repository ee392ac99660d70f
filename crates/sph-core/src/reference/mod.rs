//! The CPU reference solver: exactly the method of SPEC.md, in f32, parallel (rayon) and
//! deterministic (every pass is a gather: the same input gives bitwise the same output).
//!
//! One step, in the order the GPU passes follow:
//! 1. [`passes::integrate`]: leapfrog kick and drift, v^{n+½} = v^{n−½} + a^n Δt,
//!    x^{n+1} = x^n + v^{n+½} Δt, then the walls;
//! 2. [`passes::hash`], [`crate::grid::counting_sort`], [`passes::reorder`]: particles sorted
//!    by cell (the sorted order is kept as the storage order);
//! 3. [`passes::density`]: ρ, p = k(ρ − ρ0) (clamped at 0 unless disabled), neighbour counts;
//! 4. [`passes::forces`]: a = g + pressure + viscosity (+ the wall terms).
//!
//! Each pass is a free function over slices, so a GPU pass can be checked against its CPU twin.

pub mod passes;
mod solver;

pub use solver::{CpuSolver, ParticleSnapshot, PassTimes};
