//! Whole-fluid measures: energy, momentum, speed, density range, and the guards of
//! VALIDATION.md (finite values, particles inside the box, no particle resting on a wall).

use crate::params::SimParams;
use glam::{DVec3, Vec3A};
use serde::Serialize;

/// Measures of the fluid at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Diagnostics {
    /// Particle count.
    pub particles: usize,
    /// Σ ½ m v² \[J\].
    pub kinetic_energy: f64,
    /// Σ −m g·x \[J\] (zero at the origin).
    pub potential_energy: f64,
    /// Σ m e(ρ)/κ, e(ρ) = k (ln(ρ/ρ0) + ρ0/ρ − 1) the elastic energy of p = k(ρ − ρ0) (0
    /// where the pressure is clamped), κ the gradient correction the pressure force is
    /// divided by \[J\].
    pub internal_energy: f64,
    /// Σ m v \[kg·m/s\].
    pub momentum: DVec3,
    /// Σ m |v| \[kg·m/s\], the scale momentum errors are measured against.
    pub momentum_scale: f64,
    /// Σ m x × v \[kg·m²/s\].
    pub angular_momentum: DVec3,
    /// Fastest particle \[m/s\].
    pub v_max: f32,
    /// Lowest density \[kg/m³\].
    pub density_min: f32,
    /// Mean density \[kg/m³\].
    pub density_mean: f32,
    /// Highest density \[kg/m³\].
    pub density_max: f32,
    /// Particles outside the box.
    pub outside_box: usize,
    /// Particles within 0.1 Δx of a wall.
    pub on_wall: usize,
    /// Particles with a non-finite position, velocity or density.
    pub non_finite: usize,
}

impl Diagnostics {
    /// Measures particles given by position, velocity v^n and density.
    pub fn compute(
        params: &SimParams,
        mass: f32,
        pos: &[Vec3A],
        vel: &[Vec3A],
        density: &[f32],
    ) -> Self {
        let m = mass as f64;
        let g = params.gravity.as_dvec3();
        let k = params.stiffness as f64 / params.gradient_correction() as f64;
        let rho0 = params.rest_density as f64;
        let (lo, hi) = (Vec3A::from(params.box_min), Vec3A::from(params.box_max));
        let eps = 1e-6 * params.spacing;
        let wall = 0.1 * params.spacing;
        let mut d = Diagnostics {
            particles: pos.len(),
            density_min: f32::INFINITY,
            density_max: f32::NEG_INFINITY,
            ..Default::default()
        };
        let mut rho_sum = 0.0f64;
        for ((x, v), &rho) in pos.iter().zip(vel).zip(density) {
            if !(x.is_finite() && v.is_finite() && rho.is_finite()) {
                d.non_finite += 1;
                continue;
            }
            let (xd, vd) = (x.as_dvec3(), v.as_dvec3());
            d.kinetic_energy += 0.5 * m * vd.length_squared();
            d.potential_energy -= m * g.dot(xd);
            let r = rho as f64;
            if r > 0.0 && (!params.clamp_pressure || r > rho0) {
                d.internal_energy += m * k * ((r / rho0).ln() + rho0 / r - 1.0);
            }
            d.momentum += m * vd;
            d.momentum_scale += m * vd.length();
            d.angular_momentum += m * xd.cross(vd);
            d.v_max = d.v_max.max(v.length());
            d.density_min = d.density_min.min(rho);
            d.density_max = d.density_max.max(rho);
            rho_sum += r;
            if x.cmplt(lo - eps).any() || x.cmpgt(hi + eps).any() {
                d.outside_box += 1;
            }
            if (*x - lo).min_element() < wall || (hi - *x).min_element() < wall {
                d.on_wall += 1;
            }
        }
        d.density_mean = (rho_sum / (pos.len() - d.non_finite).max(1) as f64) as f32;
        d
    }

    /// Kinetic + potential + internal energy \[J\].
    pub fn total_energy(&self) -> f64 {
        self.kinetic_energy + self.potential_energy + self.internal_energy
    }

    /// The guards of VALIDATION.md for a fluid of height `height` \[m\]: everything finite,
    /// ρ > 0, everything inside the box, v_max ≤ 10 √(g H). `Err` says which failed.
    pub fn check_guards(&self, params: &SimParams, height: f32) -> Result<(), String> {
        if self.non_finite > 0 {
            return Err(format!(
                "{} particles have non-finite values",
                self.non_finite
            ));
        }
        if self.density_min <= 0.0 {
            return Err(format!("density {} ≤ 0", self.density_min));
        }
        if self.outside_box > 0 {
            return Err(format!("{} particles outside the box", self.outside_box));
        }
        let limit = 10.0 * (params.gravity.length() * height).sqrt();
        if params.gravity.length() > 0.0 && self.v_max > limit {
            return Err(format!("v_max {} m/s > 10 √(gH) = {limit} m/s", self.v_max));
        }
        Ok(())
    }
}
