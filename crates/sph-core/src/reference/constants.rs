//! The per-run values the CPU twins share, computed once from the parameters (and handed to
//! the GPU as its parameter block, so both sides use bitwise the same values).

use crate::kernels::{viscosity_coef, Kernels};
use crate::params::SimParams;
use glam::Vec3A;

/// Constants of the force and density sums, computed once per run from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constants {
    /// The kernels of the formulation at h.
    pub kernels: Kernels,
    /// Particle mass \[kg\].
    pub mass: f32,
    /// Rest density ρ0 \[kg/m³\].
    pub rest_density: f32,
    /// Equation-of-state stiffness k \[Pa·m³/kg\]: p = k (ρ − ρ0).
    pub stiffness: f32,
    /// Negative pressures set to 0 (no tension).
    pub clamp_pressure: bool,
    /// The mirror walls' missing-neighbour term is added to density and forces.
    pub wall_correction: bool,
    /// No-slip walls: the mirror images beyond a wall move opposite to the fluid.
    pub no_slip: bool,
    /// Gravity \[m/s²\].
    pub gravity: Vec3A,
    /// The box's lower corner \[m\].
    pub box_min: Vec3A,
    /// The box's upper corner \[m\].
    pub box_max: Vec3A,
    /// Coefficient of restitution: a particle that hits a wall has its normal velocity reversed
    /// and scaled by this.
    pub restitution: f32,
    /// m μ 45/(π h⁶).
    pub viscosity_coef: f32,
}

impl Constants {
    /// The constants for `params` with particle mass `mass`.
    pub fn new(params: &SimParams, mass: f32) -> Self {
        let h = params.h;
        Self {
            kernels: Kernels::new(params.formulation, h, params.gradient_correction()),
            mass,
            rest_density: params.rest_density,
            stiffness: params.stiffness,
            clamp_pressure: params.clamp_pressure,
            wall_correction: params.wall_correction,
            no_slip: params.no_slip,
            gravity: params.gravity.into(),
            box_min: params.box_min.into(),
            box_max: params.box_max.into(),
            restitution: params.restitution,
            viscosity_coef: viscosity_coef(mass * params.viscosity, h),
        }
    }

    /// Equation of state.
    #[inline]
    pub fn pressure(&self, density: f32) -> f32 {
        let p = self.stiffness * (density - self.rest_density);
        if self.clamp_pressure {
            p.max(0.0)
        } else {
            p
        }
    }
}
