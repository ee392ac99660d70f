// The particles as spheres: one camera-facing quad per particle, read straight from the
// simulation's state buffer (no copy), ray-cast per pixel against the exact sphere so that the
// normal and the written depth are the sphere's, and spheres cut into each other correctly.

#import common
#import view

@group(0) @binding(0) var<uniform> v: View;
@group(0) @binding(1) var<storage, read> particles: array<Particle>;

// Vertices of a particle's quad, two triangles (sph_viewer::renderer::QUAD_VERTICES draws them).
const QUAD_VERTICES: u32 = 6u;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // The point of the quad this fragment lies on, view space.
    @location(0) on_quad: vec3<f32>,
    @location(1) @interpolate(flat) center: vec3<f32>,
    @location(2) @interpolate(flat) color: vec3<f32>,
}

// sRGB-ish stops, deep blue (still / light) to red (fast / dense).
fn ramp(t: f32) -> vec3<f32> {
    let s = clamp(t, 0.0, 1.0) * 3.0;
    let c0 = vec3<f32>(0.08, 0.28, 0.85);
    let c1 = vec3<f32>(0.15, 0.78, 0.92);
    let c2 = vec3<f32>(0.98, 0.86, 0.30);
    let c3 = vec3<f32>(0.92, 0.22, 0.12);
    var c: vec3<f32>;
    if s < 1.0 {
        c = mix(c0, c1, s);
    } else if s < 2.0 {
        c = mix(c1, c2, s - 1.0);
    } else {
        c = mix(c2, c3, s - 2.0);
    }
    // The ramp is picked by eye in sRGB; the target encodes linear values.
    return pow(c, vec3<f32>(2.2));
}

fn particle_color(p: Particle) -> vec3<f32> {
    if non_finite3(p.vel) || non_finite(p.density) {
        return vec3<f32>(1.0, 0.0, 1.0);
    }
    if v.color_mode == COLOR_BY_DENSITY {
        return ramp(0.5 + 0.5 * (p.density - v.rest_density) / v.density_range);
    }
    return ramp(length(p.vel) / v.speed_max);
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> VsOut {
    var corners = array<vec2<f32>, QUAD_VERTICES>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let p = particles[ii];
    let c = (v.view * vec4<f32>(p.pos, 1.0)).xyz;
    let r = v.radius;
    let d = length(c);
    var out: VsOut;
    out.center = c;
    out.color = particle_color(p);
    if d <= r * 1.001 || non_finite3(p.pos) {
        // The eye is inside this sphere (or it has no place): draw nothing rather than garbage.
        out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        out.on_quad = c;
        return out;
    }
    // The quad is perpendicular to the line of sight to the centre, so the silhouette on it is
    // a circle; at distance t from the eye its radius is t r / sqrt(d^2 - r^2) (the tangent
    // cone), not r. It stands at the sphere's nearest point, t = d - r, so that every depth
    // the fragment stage writes lies behind the quad's own: the depth test can then run
    // before the fragment stage (`EARLY_DEPTH`, conservative depth "greater or equal").
    let dir = c / d;
    let up = select(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(1.0, 0.0, 0.0), abs(dir.y) > 0.9);
    let u = normalize(cross(dir, up));
    let w = cross(u, dir);
    let t = d - r;
    let half = t * r / sqrt(d * d - r * r);
    let k = corners[vi];
    let q = dir * t + (k.x * u + k.y * w) * half;
    out.clip = v.proj * vec4<f32>(q, 1.0);
    out.on_quad = q;
    return out;
}

struct FsOut {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fs_main(in: VsOut) -> FsOut {
    let r = v.radius;
    // The eye is the view-space origin: intersect its ray through this pixel with the sphere.
    let ray = normalize(in.on_quad);
    let b = dot(ray, in.center);
    let disc = b * b - (dot(in.center, in.center) - r * r);
    if disc < 0.0 {
        discard;
    }
    let hit = ray * (b - sqrt(disc));
    let n = (hit - in.center) / r;
    let clip = v.proj * vec4<f32>(hit, 1.0);

    let l = v.light_dir;
    let diffuse = max(dot(n, l), 0.0);
    let half_vec = normalize(l - ray);
    let specular = pow(max(dot(n, half_vec), 0.0), 40.0);
    // Light from behind the viewer's shoulder and a little ambient; the rim term separates
    // touching spheres of the same colour.
    let rim = 1.0 - 0.35 * pow(1.0 - max(dot(n, -ray), 0.0), 2.0);
    let lit = in.color * (0.18 + 0.82 * diffuse) * rim + vec3<f32>(0.4 * specular);

    var out: FsOut;
    out.color = vec4<f32>(lit, 1.0);
    out.depth = clip.z / clip.w;
    return out;
}
