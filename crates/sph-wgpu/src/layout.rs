//! Rust twins of the structs the shaders share (`shaders/shared/common.wgsl`,
//! `shaders/diagnostics.wgsl`). `tests/layout.rs` checks each against naga's layout of the
//! shader, so a field added on one side only fails a test.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use sph_core::grid::Grid;
use sph_core::reference::passes::Constants;
use sph_core::{Derived, Formulation, SimParams};

/// `GpuParams::formulation` of [`Formulation::Consistent`] (WGSL `FORMULATION_CONSISTENT`).
pub const FORMULATION_CONSISTENT: u32 = 0;
/// `GpuParams::formulation` of [`Formulation::Classic`] (WGSL `FORMULATION_CLASSIC`).
pub const FORMULATION_CLASSIC: u32 = 1;

/// The uniform parameter block of every pass (WGSL `Params`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuParams {
    pub box_min: [f32; 3],
    pub h: f32,
    pub box_max: [f32; 3],
    pub h2: f32,
    pub gravity: [f32; 3],
    pub mass: f32,
    pub grid_origin: [f32; 3],
    pub cell: f32,
    pub grid_dims: [u32; 3],
    pub num_cells: u32,
    pub num_particles: u32,
    /// [`FORMULATION_CONSISTENT`] or [`FORMULATION_CLASSIC`].
    pub formulation: u32,
    pub clamp_pressure: u32,
    pub wall_correction: u32,
    pub rest_density: f32,
    pub stiffness: f32,
    pub restitution: f32,
    pub dt: f32,
    pub density_coef: f32,
    pub gradient_coef: f32,
    pub viscosity_coef: f32,
    pub half_dt: f32,
    pub spacing: f32,
    pub no_slip: u32,
    /// k/κ: the elastic energy's stiffness, κ the gradient correction (diagnostics only).
    pub energy_stiffness: f32,
    pub _pad: u32,
}

impl GpuParams {
    /// The block for `n` particles. The kernel constants come from the CPU reference's
    /// [`Constants`], so both sides use bitwise the same values.
    pub fn new(params: &SimParams, derived: &Derived, grid: &Grid, n: u32) -> Self {
        let c = Constants::new(params, derived.mass);
        Self {
            box_min: params.box_min.to_array(),
            h: c.h,
            box_max: params.box_max.to_array(),
            h2: c.h2,
            gravity: params.gravity.to_array(),
            mass: c.mass,
            grid_origin: grid.origin.to_array(),
            cell: grid.cell,
            grid_dims: grid.dims.to_array(),
            num_cells: grid.num_cells() as u32,
            num_particles: n,
            formulation: match params.formulation {
                Formulation::Consistent => FORMULATION_CONSISTENT,
                Formulation::Classic => FORMULATION_CLASSIC,
            },
            clamp_pressure: params.clamp_pressure as u32,
            wall_correction: params.wall_correction as u32,
            rest_density: c.rest_density,
            stiffness: c.stiffness,
            restitution: c.restitution,
            dt: derived.dt,
            density_coef: c.density_coef,
            gradient_coef: c.gradient_coef,
            viscosity_coef: c.viscosity_coef,
            half_dt: 0.5 * derived.dt,
            spacing: params.spacing,
            no_slip: c.no_slip as u32,
            energy_stiffness: (params.stiffness as f64 / params.gradient_correction() as f64)
                as f32,
            _pad: 0,
        }
    }
}

/// One particle as the GPU stores it (WGSL `Particle`), 48 bytes. The position comes first,
/// so a renderer binds [`crate::Simulation::particle_buffer`] as an instance buffer with a
/// `Float32x3` attribute at offset 0 and a stride of `size_of::<GpuParticle>()`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuParticle {
    /// Position x^n \[m\].
    pub pos: [f32; 3],
    /// Index of the particle in the scene.
    pub id: u32,
    /// Half-step velocity v^{n−½} \[m/s\].
    pub vel: [f32; 3],
    /// Density ρ^n \[kg/m³\].
    pub density: f32,
    /// Acceleration a^n \[m/s²\].
    pub acc: [f32; 3],
    /// Pressure p^n \[Pa\].
    pub pressure: f32,
}

impl GpuParticle {
    /// A particle at `pos` moving at `vel`, with index `id`.
    pub fn new(pos: Vec3, vel: Vec3, id: u32) -> Self {
        Self {
            pos: pos.to_array(),
            id,
            vel: vel.to_array(),
            ..Self::default()
        }
    }
}

/// The reduced guards and measures (WGSL `Diag`), in f32.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuDiagnostics {
    pub kinetic: f32,
    pub potential: f32,
    pub internal: f32,
    pub momentum_scale: f32,
    pub momentum: [f32; 3],
    pub v_max: f32,
    pub angular: [f32; 3],
    pub density_min: f32,
    pub density_max: f32,
    pub density_sum: f32,
    pub outside_box: u32,
    pub on_wall: u32,
    pub non_finite: u32,
    /// Particles whose cell, before the clamp to the border cells, lies outside the grid.
    pub out_of_grid: u32,
    /// Particles with finite values (those the sums are over).
    pub finite: u32,
    /// Particles whose id is not below the particle count.
    pub bad_id: u32,
}

/// Uniform of one scan level and of the diagnostics' final fold (WGSL `ScanParams`, `DiagParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLen {
    pub len: u32,
    pub _pad: [u32; 3],
}
