// Shared by the anisotropic kernel's passes (Yu & Turk 2013; the CPU reference is sph-core
// `surface::anisotropy`, whose arithmetic these passes repeat in the same expression order,
// so the GPU's ellipsoids are the CPU's bit for bit): the stretched metaball of a particle,
// the parameter block of the neighbour sums and the keep step, and the neighbour cells.
#import surface

// sph-core `surface::Ellipsoid` (a layout test checks size and offsets): the field at x is
// amplitude * f(s), s^2 = d^T N d, d = x - centre, for s < 1.
struct Ellipsoid {
    centre: array<f32, 3>,
    // det G = 1 / (sigma_1 sigma_2 sigma_3); 0 for "no metaball" (the keep step's).
    amplitude: f32,
    // N as xx, yy, zz, xy, xz, yz [1/m^2].
    matrix: array<f32, 6>,
    // Half-sides of the bounding box of {s < 1} [m].
    reach: array<f32, 3>,
    // The particle's own position [m] (the centre before smoothing).
    particle: array<f32, 3>,
}

// Matches `sph_wgpu::surface::GpuAnisoParams` (a layout test checks size and offsets).
struct AnisoParams {
    // The neighbour cells (sph-core `NeighbourGrid`): cell (0, 0, 0)'s lower corner [m],
    // 1 / edge [1/m], cells per axis and in all.
    cell_origin: vec3<f32>,
    cell_inv: f32,
    cell_dims: vec3<u32>,
    num_cells: u32,
    // R^2 [m^2] and 1 / lambda_b (the bulk's covariance) [1/m^2].
    radius2: f32,
    inv_bulk: f32,
    // AnisotropyParams: lambda, k_r, k_n, sigma_max, N_eps.
    smoothing: f32,
    max_ratio: f32,
    isolated: f32,
    max_stretch: f32,
    min_neighbours: u32,
    // The keep step: gamma * iso * plateau (raw), k_n R [m], 1 / (k_n R)^2 [1/m^2].
    keep_floor: f32,
    keep_radius: f32,
    keep_inv2: f32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(7) var<uniform> aniso: AnisoParams;

fn vec3_of(a: array<f32, 3>) -> vec3<f32> {
    return vec3<f32>(a[0], a[1], a[2]);
}

// sph-core `NeighbourGrid::cell_of`: the cell holding p, clamped to the grid.
fn neighbour_cell_index(p: vec3<f32>) -> u32 {
    let c = min(vec3<u32>(floor((p - aniso.cell_origin) * aniso.cell_inv)), aniso.cell_dims - 1u);
    return c.x + aniso.cell_dims.x * (c.y + aniso.cell_dims.y * c.z);
}
