//! Shared by the pool-at-rest tests of both CPU solvers (`boundary_cpu`, `dfsph_boundary_cpu`):
//! the least-squares slope and what a settled pool is judged by.
#![allow(dead_code)]

pub const G: f64 = 9.81;

/// Least-squares slope of y against x.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// What a settled pool is judged by.
#[derive(Debug)]
pub struct Rest {
    /// Pressure slope against depth over ρ0 g, minus 1 (fitted between 0.2 and 0.8 of the depth).
    pub slope_error: f64,
    /// Largest |ρ/ρ0 − 1| of the particles within 1.5 Δx of a boundary surface (deeper than h).
    pub boundary_density_error: f32,
    /// Particles counted there.
    pub near_boundary: usize,
    /// v_max / √(g H).
    pub v_max: f64,
    /// Fluid particles inside the obstacles' or outside the containers' meshes (the meshes'
    /// own inside test, not the solver's).
    pub leaked: usize,
}
