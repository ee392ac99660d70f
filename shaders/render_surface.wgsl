// The fluid's surface mesh, drawn from the buffers the GPU surface passes wrote
// (sph_wgpu::surface::GpuMesh): each vertex of the draw pulls its triangle corner from
// `indices`, then its position and normal, so the mesh never crosses to the CPU. Shaded as
// water: a blue body, the light's diffuse and specular terms, and more sky near grazing
// angles (Schlick's Fresnel term).

#import view

@group(0) @binding(0) var<uniform> v: View;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> normals: array<f32>;
@group(0) @binding(3) var<storage, read> indices: array<u32>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // View space.
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VsOut {
    let k = 3u * indices[vi];
    let p = vec3<f32>(positions[k], positions[k + 1u], positions[k + 2u]);
    let n = vec3<f32>(normals[k], normals[k + 1u], normals[k + 2u]);
    var out: VsOut;
    let q = v.view * vec4<f32>(p, 1.0);
    out.clip = v.proj * q;
    out.pos = q.xyz;
    // The view matrix is a rotation and a translation: normals turn as directions do.
    out.normal = (v.view * vec4<f32>(n, 0.0)).xyz;
    return out;
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Seen from inside (through a cut or from within the box), the back face turns to the eye.
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let to_eye = normalize(-in.pos);
    let l = v.light_dir;
    let diffuse = max(dot(n, l), 0.0);
    let specular = pow(max(dot(n, normalize(l + to_eye)), 0.0), 60.0);
    let cos_view = clamp(dot(n, to_eye), 0.0, 1.0);
    let fresnel = 0.02 + 0.98 * pow(1.0 - cos_view, 5.0);
    // Linear RGB.
    let body = vec3<f32>(0.010, 0.080, 0.220);
    let sky = vec3<f32>(0.300, 0.420, 0.550);
    let lit = body * (0.25 + 0.75 * diffuse) + sky * fresnel + vec3<f32>(0.8 * specular);
    return vec4<f32>(lit, 1.0);
}
