//! Anisotropic kernels (Yu & Turk 2013, "Reconstructing surfaces of particle-based fluids
//! using anisotropic kernels"): each particle's metaball is stretched along the spread of its
//! neighbours, so that sheets, filaments and flying droplets keep a surface.
//!
//! For particle i and its neighbours j closer than R (the influence radius), with weights
//! w_ij = 1 − (r_ij/R)³ (itself included, w = 1):
//!
//! 1. the weighted mean x^w_i = Σ w_ij x_j / Σ w_ij and covariance
//!    C_i = Σ w_ij (x_j − x^w_i)(x_j − x^w_i)ᵀ / Σ w_ij;
//! 2. its eigenvalues λ₁ ≥ λ₂ ≥ λ₃ (cyclic Jacobi, [`symmetric_eigen`]) give the stretch of
//!    each principal axis, σ_k = √(λ_k / λ_b), where λ_b is the same covariance over a full
//!    lattice neighbourhood ([`lattice_spread`]): a particle deep in the fluid has σ ≈ 1 and
//!    keeps its sphere;
//! 3. the stretches are clamped: σ_k ≥ σ₁ / k_r (no needle thinner than `max_ratio`), and
//!    within [k_n, σ_max] (`isolated`, `max_stretch`); a particle with fewer than N_ε
//!    neighbours (`min_neighbours`) gets σ = k_n on every axis, a small ball of about its own
//!    volume;
//! 4. its metaball is centred at x̄_i = (1 − λ) x_i + λ x^w_i (`smoothing`, Yu & Turk's
//!    Laplacian smoothing of the centres) and reads f(‖G_i (x − x̄_i)‖ / R) · det G_i, with
//!    G_i = Q diag(1/σ) Qᵀ: the ellipsoid of semi-axes σ_k R, whose integral equals the
//!    sphere's, so the field of the bulk, and its normalisation by the lattice plateau, do
//!    not change;
//! 5. after the field is summed, every particle whose point reads below γ times the iso
//!    value (`keep`) gets a small ball of radius k_n R that lifts it to that
//!    ([`keep_particles`]): sparse spray, whose stretched kernels overlap too little, stays
//!    in the mesh. Not in Yu & Turk; measured on the dam break (benches/README.md), it took
//!    the particles outside the mesh at frame 30 from 2.2% to 0.
//!
//! A flat free surface: its particles' neighbourhoods are half-spaces, the normal spread
//! shrinks (σ_n ≈ 0.55) and the tangential ones stay (σ_t ≈ 1), so the surface stays a plane
//! and its bumps flatten. A sheet one particle thick: σ_n is clamped at k_n, the in-plane
//! stretch about 1.1, and the sheet's field passes the iso value that the isotropic field
//! of a sheet never reaches. A lone particle: f(s)/k_n³ over a ball of radius k_n R.

use super::bricks::ActiveBricks;
use super::field::{BrickField, SampleGrid, ScalarField};
use glam::{Mat3, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which metaball each particle contributes to the field.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SurfaceKernel {
    /// The same sphere of radius R for every particle (the original method): flying droplets
    /// and sheets thinner than about two spacings leave no surface. The library's default
    /// (the cheaper one, for the viewer's mesh of every frame); `sph mesh` and `sph run
    /// --mesh` default to [`Self::Anisotropic`], on the CPU and the GPU alike.
    #[default]
    Isotropic,
    /// Each particle's sphere stretched along the spread of its neighbours (Yu & Turk 2013;
    /// [`AnisotropyParams`]): spray stays as small blobs, sheets stay closed, flat faces stay
    /// flat. On the CPU ([`ellipsoids`]) and the GPU mesher (sph-wgpu `surface`), whose
    /// ellipsoids are these bit for bit.
    Anisotropic,
}

impl SurfaceKernel {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Isotropic => "isotropic",
            Self::Anisotropic => "anisotropic",
        }
    }
}

/// Settings of the anisotropic kernels (Yu & Turk's k_r, k_n, N_ε and λ). The defaults were
/// chosen on the dam break's splashing frames (benches/README.md); each is dimensionless.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnisotropyParams {
    /// k_r: the most the longest axis of an ellipsoid may be to its shortest. Default 4
    /// (Yu & Turk's). Allowed 1–16; 1 makes every kernel a sphere.
    pub max_ratio: f32,
    /// k_n: the stretch of a particle with too few neighbours, and the least of any axis,
    /// in units of R. Default 0.4: a lone particle's ball then encloses about 0.8 Δx³ at the
    /// default radius and iso. Allowed 0.1–1.
    pub isolated: f32,
    /// σ_max: the most any axis may be stretched, in units of R (bounds each particle's
    /// reach, so the work per particle). Default 1.5 (a filament's spread gives about 1.3).
    /// Allowed 1–4.
    pub max_stretch: f32,
    /// N_ε: a particle with fewer neighbours within R is a ball of stretch k_n (its spread
    /// says little). Default 4. Allowed 1–64.
    pub min_neighbours: u32,
    /// λ: how far each centre moves toward its neighbours' weighted mean. Default 0.2. It
    /// pulls the surface inward (by up to λ·0.9Δx at a flat face), which offsets the volume
    /// the anisotropy and [`keep`](Self::keep) add: on the dam break's frames 0, 15, 22 and
    /// 30, λ = 0.2 gives 0.98–1.03 of the fluid's volume, λ = 0 1.03–1.07. Yu & Turk use
    /// 0.9 to hide the particles' bumps, which the anisotropy already flattens. Allowed 0–1.
    pub smoothing: f32,
    /// γ: every particle whose point the field leaves below γ times the iso value gets its
    /// own metaball raised until the point reads that ([`keep_particles`]), so that sparse
    /// spray (particles farther apart than the spacing, whose stretched kernels overlap too
    /// little) stays in the mesh. Default 1.5; 0 turns it off. Allowed 0 or 1–4.
    pub keep: f32,
}

impl Default for AnisotropyParams {
    fn default() -> Self {
        Self {
            max_ratio: 4.0,
            isolated: 0.4,
            max_stretch: 1.5,
            min_neighbours: 4,
            smoothing: 0.2,
            keep: 1.5,
        }
    }
}

/// One particle's stretched metaball: the field at x is `amplitude · f(s)` with
/// s² = dᵀ N d, d = x − centre, for s < 1, where N = MᵀM and M = G / R; it reaches at most
/// `reach` from its centre along each axis (the half-sides of the ellipsoid's bounding box).
///
/// Plain old data of 16 f32, the centre first, so that a GPU stage can read it as a
/// particle buffer of stride 16 words (the GPU mesher's `Ellipsoid` in
/// `shaders/shared/surface_aniso.wgsl`, checked by a layout test).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Ellipsoid {
    /// The metaball's centre \[m\].
    pub centre: [f32; 3],
    /// det G = 1 / (σ₁σ₂σ₃): the factor that keeps the ellipsoid's integral the sphere's.
    pub amplitude: f32,
    /// N = (G/R)², symmetric, as xx, yy, zz, xy, xz, yz \[1/m²\].
    pub matrix: [f32; 6],
    /// Half-sides of the bounding box of {s < 1} \[m\].
    pub reach: [f32; 3],
    /// The particle's own position \[m\] (the centre before smoothing), where the keep
    /// step reads the field and puts its ball ([`keep_particles`]).
    pub particle: [f32; 3],
}

impl Ellipsoid {
    /// The sphere of radius `radius` \[m\] at `centre`, as the isotropic kernel has it.
    pub fn sphere(centre: Vec3, radius: f32) -> Self {
        let inv2 = 1.0 / (radius * radius);
        Self {
            centre: centre.to_array(),
            amplitude: 1.0,
            matrix: [inv2, inv2, inv2, 0.0, 0.0, 0.0],
            reach: [radius; 3],
            particle: centre.to_array(),
        }
    }

    /// s² = dᵀ N d for an offset d from the centre, as the rows of the splat evaluate it:
    /// A dx² + 2 b dx + C with A, b, C from [`Self::row`].
    #[inline]
    pub fn s2(&self, d: Vec3) -> f32 {
        let (a, b, c) = self.row(d.y, d.z);
        (a * d.x + 2.0 * b) * d.x + c
    }

    /// s = √(dᵀ N d), 1 at the ellipsoid's surface.
    #[inline]
    pub fn s(&self, d: Vec3) -> f32 {
        self.s2(d).max(0.0).sqrt()
    }

    /// The quadratic in dx of s² along a row of fixed offsets dy, dz: (A, b, C) with
    /// s² = A dx² + 2 b dx + C.
    #[inline]
    pub fn row(&self, dy: f32, dz: f32) -> (f32, f32, f32) {
        let n = &self.matrix;
        let b = n[3] * dy + n[4] * dz;
        let c = (n[1] * dy + 2.0 * n[5] * dz) * dy + n[2] * dz * dz;
        (n[0], b, c)
    }
}

/// λ_b: the weighted variance along one axis, Σ w x² / Σ w with w = 1 − (r/R)³, over the
/// sites of a cubic lattice of spacing 1 within `ratio` = R/Δx of a site (itself included),
/// in units of Δx². The covariance of a particle deep in the fluid; it tends to 3R²/20 for
/// large ratios (the continuum ball with these weights).
pub fn lattice_spread(ratio: f64) -> f64 {
    let n = ratio.ceil() as i64;
    let (mut sum_w, mut sum_wx2) = (0.0f64, 0.0f64);
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r2 = (i * i + j * j + k * k) as f64;
                let q = r2.sqrt() / ratio;
                if q < 1.0 {
                    let w = 1.0 - q * q * q;
                    sum_w += w;
                    sum_wx2 += w * (i * i) as f64;
                }
            }
        }
    }
    sum_wx2 / sum_w
}

/// Eigenvalues (descending) and unit eigenvectors (the columns, in the same order) of a
/// symmetric 3×3 matrix, by cyclic Jacobi rotations: at most 8 sweeps, stopping when the
/// off-diagonal part is below 1e-12 of the diagonal.
pub fn symmetric_eigen(a: Mat3) -> ([f32; 3], Mat3) {
    let mut m = a.to_cols_array_2d();
    let mut v = [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..8 {
        let off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
        let diag = m[0][0] * m[0][0] + m[1][1] * m[1][1] + m[2][2] * m[2][2];
        if off <= 1e-12 * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            let apq = m[p][q];
            if apq == 0.0 {
                continue;
            }
            // The rotation that zeroes m[p][q] (Golub & Van Loan, the smaller angle).
            let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // Columns p and q (entry [k][p] of each row k), then rows p and q.
            for row in &mut m {
                let (mkp, mkq) = (row[p], row[q]);
                row[p] = c * mkp - s * mkq;
                row[q] = s * mkp + c * mkq;
            }
            let (rp, rq) = (m[p], m[q]);
            m[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
            m[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| m[j][j].total_cmp(&m[i][i]));
    let values = order.map(|i| m[i][i]);
    let cols = order.map(|i| Vec3::new(v[0][i], v[1][i], v[2][i]));
    (values, Mat3::from_cols(cols[0], cols[1], cols[2]))
}

/// The stretches σ₁ ≥ σ₂ ≥ σ₃ (units of R) for covariance eigenvalues `values` (descending,
/// in units of the bulk's λ_b) of a particle with `neighbours` neighbours.
pub fn stretches(values: [f32; 3], neighbours: u32, p: &AnisotropyParams) -> [f32; 3] {
    if neighbours < p.min_neighbours {
        return [p.isolated; 3];
    }
    let s1 = values[0].max(0.0).sqrt();
    values.map(|v| {
        v.max(0.0)
            .sqrt()
            .max(s1 / p.max_ratio)
            .clamp(p.isolated, p.max_stretch)
    })
}

/// The ellipsoid of axes `q` (columns, unit) and stretches `sigma` (units of `radius` \[m\])
/// at `centre` (also its `particle`).
pub fn ellipsoid(centre: Vec3, q: Mat3, sigma: [f32; 3], radius: f32) -> Ellipsoid {
    // N = Q diag(1/(σR)²) Qᵀ, and its inverse's diagonal gives the bounding box:
    // reach_a = R √(Σ_k σ_k² Q_ak²).
    let inv = sigma.map(|s| 1.0 / (s * s * radius * radius));
    let (c0, c1, c2) = (q.x_axis, q.y_axis, q.z_axis);
    let entry = |a: usize, b: usize| {
        inv[0] * c0[a] * c0[b] + inv[1] * c1[a] * c1[b] + inv[2] * c2[a] * c2[b]
    };
    let reach = |a: usize| {
        radius
            * (sigma[0] * sigma[0] * c0[a] * c0[a]
                + sigma[1] * sigma[1] * c1[a] * c1[a]
                + sigma[2] * sigma[2] * c2[a] * c2[a])
                .sqrt()
    };
    Ellipsoid {
        centre: centre.to_array(),
        amplitude: 1.0 / (sigma[0] * sigma[1] * sigma[2]),
        matrix: [
            entry(0, 0),
            entry(1, 1),
            entry(2, 2),
            entry(0, 1),
            entry(0, 2),
            entry(1, 2),
        ],
        reach: [reach(0), reach(1), reach(2)],
        particle: centre.to_array(),
    }
}

/// The extra metaballs that keep every particle in the mesh: for particle j whose point the
/// field reads below `floor` (raw, γ · iso · P), a ball of the isolated particles' radius
/// k_n R at x_j whose amplitude raises the field there to `floor`: floor − φ(x_j). A small
/// ball, so that the particle is enclosed with about its own volume, where raising its own
/// (perhaps wide) ellipsoid would swell the whole neighbourhood. The field is read by
/// [`ScalarField::sample`]; the balls, added to it ([`super::field::add_ellipsoids`]), only
/// raise it, so no particle that was inside leaves. In input order.
pub fn keep_particles(
    field: &ScalarField,
    positions: &[Vec3],
    radius: f32,
    floor: f32,
    params: &AnisotropyParams,
) -> Vec<Ellipsoid> {
    positions
        .par_iter()
        .filter_map(|&p| {
            let phi = field.sample(p);
            (phi < floor).then(|| Ellipsoid {
                amplitude: floor - phi,
                ..Ellipsoid::sphere(p, params.isolated * radius)
            })
        })
        .collect()
}

/// The GPU keep pass's twin (`shaders/surface_keep.wgsl`): [`keep_particles`] over the
/// fixed-point field of the active bricks ([`BrickField::sample`]), one entry per ellipsoid
/// in input order, at its `particle`: the ball of radius `keep_radius` \[m\] (k_n R) whose
/// amplitude lifts the point to `floor`, or all zeros (amplitude 0: no ball) where the point
/// reads `floor` already, lies off the grid, or its cell's lowest point lies in no active
/// brick (the grid's padding and the bricks' reach rule both out).
pub fn brick_keep(
    field: &BrickField,
    grid: &SampleGrid,
    bricks: &ActiveBricks,
    from_fixed: f32,
    ellipsoids: &[Ellipsoid],
    floor: f32,
    keep_radius: f32,
) -> Vec<Ellipsoid> {
    ellipsoids
        .iter()
        .map(|e| {
            let p = Vec3::from_array(e.particle);
            let (u, d) = ((p - grid.origin) / grid.cell, grid.dims);
            if d.min_element() < 2 || u.min_element() < 0.0 || u.cmpgt((d - 1).as_vec3()).any() {
                return Ellipsoid::default();
            }
            if bricks.index_of(u.floor().as_uvec3().min(d - 2)).is_none() {
                return Ellipsoid::default();
            }
            let phi = field.sample(grid, bricks, from_fixed, p);
            if phi < floor {
                Ellipsoid {
                    amplitude: floor - phi,
                    ..Ellipsoid::sphere(p, keep_radius)
                }
            } else {
                Ellipsoid::default()
            }
        })
        .collect()
}

/// The cubic cells of the neighbour sums over the particles' bounding box `lo`..`hi`: edge
/// at least R, so that the 27 cells around a particle hold its neighbours; wider where the
/// box is large, so that there are at most 256³ of them whatever the positions (the work then
/// grows, the memory does not). The GPU's neighbour pass (sph-wgpu `surface::anisotropy`)
/// gets the same numbers from the same box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeighbourGrid {
    /// The lower corner of cell (0, 0, 0): the box's `lo` \[m\].
    pub origin: Vec3,
    /// 1 / the cells' edge \[1/m\].
    pub inv: f32,
    /// Cells per axis (1 to 256).
    pub dims: [u32; 3],
}

impl NeighbourGrid {
    /// The cells over the box `lo`..`hi` \[m\] for influence radius `radius` \[m\].
    pub fn around(lo: Vec3, hi: Vec3, radius: f32) -> Self {
        let edge = radius.max((hi - lo).max_element() / 256.0);
        let inv = 1.0 / edge;
        let dims = ((hi - lo) * inv)
            .floor()
            .as_uvec3()
            .to_array()
            .map(|d| d.min(255) + 1);
        Self {
            origin: lo,
            inv,
            dims,
        }
    }

    /// Cells in all.
    pub fn len(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// Never: a grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The index (x fastest) of the cell holding `p` (clamped to the grid).
    pub fn cell_of(&self, p: Vec3) -> usize {
        let dims = self.dims;
        let c = ((p - self.origin) * self.inv).floor().as_uvec3();
        let c = [
            c.x.min(dims[0] - 1),
            c.y.min(dims[1] - 1),
            c.z.min(dims[2] - 1),
        ];
        (c[0] as usize) + dims[0] as usize * (c[1] as usize + dims[1] as usize * c[2] as usize)
    }
}

/// The particles sorted into the cells of a [`NeighbourGrid`] (a stable counting sort), for
/// the neighbour sums; the GPU's neighbour pass leaves the same `order` and `start`.
#[derive(Clone, Debug, PartialEq)]
pub struct NeighbourCells {
    /// The cells.
    pub grid: NeighbourGrid,
    /// Particle indices, cell by cell (x fastest), ascending within a cell.
    pub order: Vec<u32>,
    /// First entry of each cell in `order`, and one past the last (cells + 1 entries).
    pub start: Vec<u32>,
}

impl NeighbourCells {
    /// The cells of radius `radius` \[m\] over `positions` (at least one, all finite).
    pub fn new(positions: &[Vec3], radius: f32) -> Self {
        let (lo, hi) = positions
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| {
                (lo.min(p), hi.max(p))
            });
        let grid = NeighbourGrid::around(lo, hi, radius);
        let count = grid.len();
        let mut start = vec![0u32; count + 1];
        let cells: Vec<usize> = positions.iter().map(|&p| grid.cell_of(p)).collect();
        for &c in &cells {
            start[c + 1] += 1;
        }
        for c in 0..count {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; positions.len()];
        for (i, &c) in cells.iter().enumerate() {
            order[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        Self { grid, order, start }
    }

    /// Calls `visit` with every particle index in the 27 cells around `p`: z, then y
    /// slowest, each row of three cells as one run of `order` (the GPU's order too).
    fn around(&self, p: Vec3, mut visit: impl FnMut(u32)) {
        let g = &self.grid;
        let c = ((p - g.origin) * g.inv).floor().as_ivec3();
        let d = g.dims.map(|d| d as i32);
        for z in (c.z - 1).max(0)..=(c.z + 1).min(d[2] - 1) {
            for y in (c.y - 1).max(0)..=(c.y + 1).min(d[1] - 1) {
                let row = d[0] as usize * (y as usize + d[1] as usize * z as usize);
                let x0 = (c.x - 1).max(0) as usize;
                let x1 = (c.x + 1).min(d[0] - 1) as usize;
                let (a, b) = (self.start[row + x0], self.start[row + x1 + 1]);
                for &j in &self.order[a as usize..b as usize] {
                    visit(j);
                }
            }
        }
    }
}

/// λ_b \[m²\]: the covariance of a particle deep in a lattice of spacing `spacing` \[m\]
/// for influence radius `radius` \[m\] ([`lattice_spread`] in metres).
pub fn bulk_spread(spacing: f32, radius: f32) -> f32 {
    (lattice_spread((radius / spacing) as f64) * (spacing as f64).powi(2)) as f32
}

/// Each particle's ellipsoid for particles at `positions` \[m\] of influence radius `radius`
/// \[m\] and lattice spacing `spacing` \[m\], in input order. Positions must be finite (as
/// [`super::surface_grid`] checks). The result does not depend on the number of threads, and
/// the memory it takes not on how far apart the particles are.
pub fn ellipsoids(
    positions: &[Vec3],
    spacing: f32,
    radius: f32,
    params: &AnisotropyParams,
) -> Vec<Ellipsoid> {
    if positions.is_empty() {
        return Vec::new();
    }
    let cells = NeighbourCells::new(positions, radius);
    let inv_bulk = 1.0 / bulk_spread(spacing, radius);
    let (r2, inv_r) = (radius * radius, 1.0 / radius);
    positions
        .par_iter()
        .map(|&xi| {
            // Sums relative to x_i, so that f32 keeps the small offsets exact far from the
            // origin too.
            let (mut sw, mut sd, mut sdd) = (0.0f32, Vec3::ZERO, Mat3::ZERO);
            let mut neighbours = 0u32;
            cells.around(xi, |j| {
                let d = positions[j as usize] - xi;
                let d2 = d.length_squared();
                if d2 >= r2 {
                    return;
                }
                let q = d2.sqrt() * inv_r;
                let w = 1.0 - q * q * q;
                sw += w;
                sd += w * d;
                sdd += w * Mat3::from_cols(d * d.x, d * d.y, d * d.z);
                neighbours += 1;
            });
            // Itself is among the visited (d = 0, w = 1).
            neighbours -= 1;
            let mean = sd / sw;
            let cov =
                sdd * (1.0 / sw) - Mat3::from_cols(mean * mean.x, mean * mean.y, mean * mean.z);
            let (values, q) = symmetric_eigen(cov * inv_bulk);
            let sigma = stretches(values, neighbours, params);
            let centre = xi + params.smoothing * mean;
            Ellipsoid {
                particle: xi.to_array(),
                ..ellipsoid(centre, q, sigma, radius)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_diagonalises_a_rotated_matrix() {
        let q = Mat3::from_quat(glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7));
        let d = Mat3::from_diagonal(Vec3::new(0.2, 3.0, 1.25));
        let a = q * d * q.transpose();
        let (values, v) = symmetric_eigen(a);
        for (got, want) in values.iter().zip([3.0, 1.25, 0.2]) {
            assert!((got - want).abs() < 1e-5, "{values:?}");
        }
        for (k, value) in values.iter().enumerate() {
            let col = v.col(k);
            let r = a * col - *value * col;
            assert!(r.length() < 1e-5, "axis {k}: residual {r}");
            assert!((col.length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn bulk_spread_tends_to_the_continuum_value() {
        for (ratio, tol) in [(2.5, 0.04), (4.0, 0.01), (8.0, 0.003)] {
            let s = lattice_spread(ratio);
            let cont = 3.0 * ratio * ratio / 20.0;
            assert!((s / cont - 1.0).abs() < tol, "ratio {ratio}: {s} vs {cont}");
        }
    }

    #[test]
    fn ellipsoid_matrix_and_reach_match_its_axes() {
        let q = Mat3::from_quat(glam::Quat::from_euler(glam::EulerRot::XYZ, 0.4, 0.2, -0.9));
        let sigma = [1.3, 0.8, 0.4];
        let r = 0.02;
        let e = ellipsoid(Vec3::new(1.0, 2.0, 3.0), q, sigma, r);
        assert!((e.amplitude - 1.0 / (1.3 * 0.8 * 0.4)).abs() < 1e-4);
        // The tip of each semi-axis lies on the unit level.
        for (k, sk) in sigma.iter().enumerate() {
            let tip = q.col(k) * *sk * r;
            assert!((e.s(tip) - 1.0).abs() < 1e-5, "axis {k}: {}", e.s(tip));
        }
        // The reach is the bounding box: points of the surface never pass it, and it is met.
        let mut widest = [0.0f32; 3];
        for i in 0..400 {
            let (u, v) = (i as f32 * 0.157, i as f32 * 0.0631);
            let dir = Vec3::new(u.cos() * v.sin(), u.sin() * v.sin(), v.cos());
            let on = dir / e.s(dir);
            for a in 0..3 {
                assert!(on[a].abs() <= e.reach[a] * (1.0 + 1e-5));
                widest[a] = widest[a].max(on[a].abs());
            }
        }
        for a in 0..3 {
            assert!(
                widest[a] > 0.97 * e.reach[a],
                "axis {a}: {widest:?} vs {:?}",
                e.reach
            );
        }
    }
}
