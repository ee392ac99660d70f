// The renderer's per-frame block, read by every render shader (render_particles.wgsl,
// render_box.wgsl, render_surface.wgsl). Its Rust twin is `sph_viewer::view::ViewUniforms`,
// laid out by encase under the same WGSL rules, so neither side pads by hand;
// crates/sph-viewer/tests/shaders.rs checks that encase's size and offsets are naga's, and that
// the COLOR_BY_* values are those of `sph_viewer::style`.

const COLOR_BY_SPEED: u32 = 0u;
const COLOR_BY_DENSITY: u32 = 1u;

struct View {
    // World to view space (right-handed, camera looking down -z).
    view: mat4x4<f32>,
    // View to clip space, depth 0..1.
    proj: mat4x4<f32>,
    box_min: vec3<f32>,
    // Sphere radius of a particle [m].
    radius: f32,
    box_max: vec3<f32>,
    // COLOR_BY_SPEED or COLOR_BY_DENSITY.
    color_mode: u32,
    // Towards the light, view space, unit length.
    light_dir: vec3<f32>,
    // The speed at the top of the colour ramp [m/s].
    speed_max: f32,
    rest_density: f32,
    // The density deviation from rest that reaches either end of the ramp [kg/m^3].
    density_range: f32,
}
