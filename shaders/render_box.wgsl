// The box's twelve edges as lines, depth-tested against the spheres.

#import view

@group(0) @binding(0) var<uniform> v: View;

// Ends of the twelve edges (sph_viewer::renderer::BOX_LINE_VERTICES draws them).
const BOX_LINE_VERTICES: u32 = 24u;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> @builtin(position) vec4<f32> {
    // Corner k has x, y, z at box_max where bit 0, 1, 2 of k is set; pairs of corners that
    // differ in one bit are the edges.
    var ends = array<u32, BOX_LINE_VERTICES>(
        0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u,
        0u, 2u, 1u, 3u, 4u, 6u, 5u, 7u,
        0u, 4u, 1u, 5u, 2u, 6u, 3u, 7u,
    );
    let k = ends[vi];
    let bits = vec3<bool>((k & 1u) != 0u, (k & 2u) != 0u, (k & 4u) != 0u);
    let p = select(v.box_min, v.box_max, bits);
    return v.proj * v.view * vec4<f32>(p, 1.0);
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return vec4<f32>(0.22, 0.23, 0.26, 1.0);
}
