//! The renderer's uniform block, WGSL `View` in `shaders/shared/view.wgsl`, read by every render
//! shader. encase lays it out by WGSL's rules, so neither side carries hand padding;
//! `tests/shaders.rs` holds the offsets encase writes to those naga computes for the shaders.

use crate::camera::OrbitCamera;
use crate::style::Style;
use encase::{ShaderType, UniformBuffer};
use glam::{Mat4, Vec3};
use sph_wgpu::Simulation;

/// The block a frame is drawn with: camera, box, light and colours.
#[derive(Clone, Copy, Debug, PartialEq, ShaderType)]
pub struct ViewUniforms {
    /// World to view space (right-handed, the camera looking down −z).
    pub view: Mat4,
    /// View to clip space, depth 0..1.
    pub proj: Mat4,
    pub box_min: Vec3,
    /// Sphere radius of a particle \[m\].
    pub radius: f32,
    pub box_max: Vec3,
    /// [`crate::ColorMode::shader_value`]: `COLOR_BY_SPEED` or `COLOR_BY_DENSITY`.
    pub color_mode: u32,
    /// Towards the light, view space, unit length.
    pub light_dir: Vec3,
    /// Speed at the top of the colour ramp \[m/s\].
    pub speed_max: f32,
    /// Rest density ρ0 \[kg/m³\], the middle of the density ramp.
    pub rest_density: f32,
    /// Density deviation from rest at either end of the ramp \[kg/m³\]; never 0, as the
    /// shader divides by it.
    pub density_range: f32,
}

impl ViewUniforms {
    /// The block for `camera` at aspect ratio `aspect`, the box `box_min`..`box_max` and `style`.
    pub fn new(
        camera: &OrbitCamera,
        aspect: f32,
        box_min: Vec3,
        box_max: Vec3,
        style: &Style,
    ) -> Self {
        // From above, left and behind the eye: the free surface is lit, the walls facing the
        // viewer are in half light.
        let light = Vec3::new(-0.4, 0.8, 0.45).normalize();
        Self {
            view: camera.view(),
            proj: camera.proj(aspect),
            box_min,
            radius: style.radius,
            box_max,
            color_mode: style.color_mode.shader_value(),
            light_dir: light,
            speed_max: style.speed_max,
            rest_density: style.rest_density,
            density_range: style.density_range.max(f32::MIN_POSITIVE),
        }
    }

    /// The block for a simulation's box.
    pub fn for_simulation(
        camera: &OrbitCamera,
        aspect: f32,
        sim: &Simulation,
        style: &Style,
    ) -> Self {
        let p = sim.params();
        Self::new(camera, aspect, p.box_min, p.box_max, style)
    }

    /// The block's bytes as the shaders read them ([`ShaderType::min_size`] of them).
    pub fn to_bytes(&self) -> Vec<u8> {
        UniformBuffer::<Vec<u8>>::content_of(self).expect("a Vec grows to hold the block")
    }
}
