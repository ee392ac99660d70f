//! How the particles are coloured and sized: the colour mode (by speed or by density, with the
//! `COLOR_BY_*` values `shaders/shared/view.wgsl` compares against) and the ramps' ends.

use glam::Vec3;
use sph_core::SimParams;
use sph_wgpu::Simulation;

/// [`ColorMode::Speed`] in the shaders (WGSL `COLOR_BY_SPEED`; `tests/shaders.rs` holds the
/// two equal).
pub const COLOR_BY_SPEED: u32 = 0;
/// [`ColorMode::Density`] in the shaders (WGSL `COLOR_BY_DENSITY`).
pub const COLOR_BY_DENSITY: u32 = 1;

/// What the particles' colour shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColorMode {
    /// |v| from 0 (blue) to [`Style::speed_max`] (red).
    #[default]
    Speed,
    /// ρ − ρ0 from −[`Style::density_range`] (blue) to +[`Style::density_range`] (red).
    Density,
}

impl ColorMode {
    /// The other mode.
    pub fn toggled(self) -> Self {
        match self {
            ColorMode::Speed => ColorMode::Density,
            ColorMode::Density => ColorMode::Speed,
        }
    }

    /// Lower-case name, for the title and the console.
    pub fn name(self) -> &'static str {
        match self {
            ColorMode::Speed => "speed",
            ColorMode::Density => "density",
        }
    }

    /// The value the shaders know this mode by (`COLOR_BY_*`).
    pub fn shader_value(self) -> u32 {
        match self {
            ColorMode::Speed => COLOR_BY_SPEED,
            ColorMode::Density => COLOR_BY_DENSITY,
        }
    }
}

/// How the particles are coloured and sized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    pub color_mode: ColorMode,
    /// Speed at the red end of the ramp \[m/s\].
    pub speed_max: f32,
    /// Density deviation at either end of the ramp \[kg/m³\].
    pub density_range: f32,
    /// Sphere radius \[m\].
    pub radius: f32,
    /// Rest density ρ0 \[kg/m³\], the middle of the density ramp.
    pub rest_density: f32,
}

impl Style {
    /// Spheres of half the particle spacing (neighbours at rest touch); the speed ramp tops
    /// out at the free-fall speed over the box's height, √(2 g H), so a dam break's surge
    /// reaches the red end; densities ±3% of ρ0 (a weakly compressible fluid's range).
    pub fn for_params(p: &SimParams) -> Self {
        let height = (p.box_max - p.box_min)
            .dot(p.gravity.normalize_or(Vec3::NEG_Y))
            .abs();
        let g = p.gravity.length();
        let speed_max = (2.0 * g * height).sqrt();
        Self {
            color_mode: ColorMode::Speed,
            speed_max: if speed_max.is_finite() && speed_max > 0.0 {
                speed_max
            } else {
                1.0
            },
            density_range: 0.03 * p.rest_density,
            radius: 0.5 * p.spacing,
            rest_density: p.rest_density,
        }
    }

    /// [`Style::for_params`] of a simulation's parameters.
    pub fn for_simulation(sim: &Simulation) -> Self {
        Self::for_params(sim.params())
    }
}
