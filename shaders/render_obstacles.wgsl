// The scene's mesh obstacles and containers, drawn with the fluid: their triangles uploaded
// once in scene coordinates at t = 0 (sph_viewer::obstacles::ObstacleMeshes), each body drawn
// as one instance whose pose at the frame's time is `bodies[instance].model`. Flat shaded from
// each triangle's own plane (no normals stored), opaque, or see-through where the body's
// alpha is below 1 (a container seen around the water inside it).

#import view

@group(0) @binding(0) var<uniform> v: View;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> indices: array<u32>;
@group(0) @binding(3) var<storage, read> bodies: array<Body>;

// One body's place and colour; its Rust twin is `sph_viewer::obstacles::BodyDraw`.
struct Body {
    // Scene coordinates at t = 0 to scene coordinates now.
    model: mat4x4<f32>,
    // Linear RGB, and the opacity.
    color: vec4<f32>,
}

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // View space.
    @location(0) pos: vec3<f32>,
    @location(1) @interpolate(flat) body: u32,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) body: u32) -> VsOut {
    let k = 3u * indices[vi];
    let p = vec3<f32>(positions[k], positions[k + 1u], positions[k + 2u]);
    let q = v.view * bodies[body].model * vec4<f32>(p, 1.0);
    var out: VsOut;
    out.clip = v.proj * q;
    out.pos = q.xyz;
    out.body = body;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    // The triangle's plane from the change of the view-space position across the pixel,
    // turned towards the eye (a container is seen from inside).
    var n = normalize(cross(dpdx(in.pos), dpdy(in.pos)));
    let to_eye = normalize(-in.pos);
    if dot(n, to_eye) < 0.0 {
        n = -n;
    }
    let c = bodies[in.body].color;
    let diffuse = max(dot(n, v.light_dir), 0.0);
    let specular = pow(max(dot(n, normalize(v.light_dir + to_eye)), 0.0), 30.0);
    let lit = c.rgb * (0.3 + 0.7 * diffuse) + vec3<f32>(0.15 * specular);
    return vec4<f32>(lit, c.a);
}
