//! The metaball scalar field and the grid it is sampled on.
//!
//! Each particle contributes f(s) = 1 − 6s⁵ + 15s⁴ − 10s³, s = r/R, for s < 1 (a quintic
//! that falls smoothly from 1 to 0 with zero first and second derivatives at both ends; f(½) =
//! ½, so one particle alone at iso ½ is a sphere of radius R/2). Contributions are summed.

use super::anisotropy::Ellipsoid;
use super::bricks::ActiveBricks;
use glam::{DVec3, UVec3, Vec3};
use rayon::prelude::*;

/// The metaball falloff f(s) = 1 − 6s⁵ + 15s⁴ − 10s³ for 0 ≤ s < 1, else 0.
#[inline]
pub fn metaball(s: f32) -> f32 {
    if s >= 1.0 {
        return 0.0;
    }
    metaball_unclamped(s)
}

/// The falloff's polynomial for 0 ≤ s ≤ 1 (exactly 0 at s = 1).
#[inline(always)]
pub(crate) fn metaball_unclamped(s: f32) -> f32 {
    let s3 = s * s * s;
    1.0 + s3 * (-10.0 + s * (15.0 - 6.0 * s))
}

/// Field value inside a large block of fluid: Σ f(|x_j|/R) over an infinite cubic lattice of
/// spacing Δx, evaluated at a lattice site, for `ratio` = R/Δx. Dividing the field by it makes
/// the interior of a fluid read 1 and a flat free surface read ½. For large ratios it tends
/// to the continuum value 4π·(5/84)·ratio³ ≈ 0.748·ratio³.
pub fn lattice_plateau(ratio: f64) -> f64 {
    let n = ratio.ceil() as i64;
    let mut sum = 0.0f64;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let s = ((i * i + j * j + k * k) as f64).sqrt() / ratio;
                if s < 1.0 {
                    sum += 1.0 - s * s * s * (10.0 - s * (15.0 - 6.0 * s));
                }
            }
        }
    }
    sum
}

/// A regular grid of sample points: point (i, j, k) lies at `origin + (i, j, k)·cell`.
/// Points are stored x fastest, then y, then z ([`SampleGrid::index`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleGrid {
    /// Position of point (0, 0, 0) \[m\]; always a whole multiple of `cell` on every axis, so
    /// meshes of different frames share one lattice of sample points.
    pub origin: Vec3,
    /// Distance between neighbouring points \[m\].
    pub cell: f32,
    /// Number of points along each axis (cells are one fewer).
    pub dims: UVec3,
}

impl SampleGrid {
    /// The grid over the bounding box of `positions`, padded by `radius` (where the field of
    /// the outermost particles ends) and one more cell: the two outermost layers of points on
    /// every side lie at least `radius` from every particle, so their field is exactly 0 and
    /// the iso-surface is closed everywhere, walls included. `None` when there is no position.
    /// Positions must be finite.
    pub fn around(positions: &[Vec3], radius: f32, cell: f32) -> Option<SampleGrid> {
        let first = *positions.first()?;
        let (lo, hi) = positions
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        // In f64, so that whole cell indices stay exact far from the origin too.
        let (r, c) = (radius as f64, cell as f64);
        let i0 = ((lo.as_dvec3() - r) / c).floor() - 1.0;
        let i1 = ((hi.as_dvec3() + r) / c).ceil() + 1.0;
        let dims = (i1 - i0 + 1.0)
            .min(DVec3::splat(u32::MAX as f64))
            .as_uvec3();
        Some(SampleGrid {
            origin: (i0 * c).as_vec3(),
            cell,
            dims,
        })
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.dims.x as usize * self.dims.y as usize * self.dims.z as usize
    }

    /// True when the grid has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Linear index of point (x, y, z).
    #[inline]
    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        x as usize + self.dims.x as usize * (y as usize + self.dims.y as usize * z as usize)
    }

    /// Position of point (x, y, z) \[m\].
    #[inline]
    pub fn point(&self, x: u32, y: u32, z: u32) -> Vec3 {
        self.origin + UVec3::new(x, y, z).as_vec3() * self.cell
    }
}

/// Values sampled at the points of a [`SampleGrid`].
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarField {
    /// Where the values are.
    pub grid: SampleGrid,
    /// One value per grid point, in [`SampleGrid::index`] order.
    pub values: Vec<f32>,
}

impl ScalarField {
    /// Value at point (x, y, z).
    #[inline]
    pub fn at(&self, x: u32, y: u32, z: u32) -> f32 {
        self.values[self.grid.index(x, y, z)]
    }

    /// ∇f at point (x, y, z) by central differences (one-sided on the grid's faces) \[1/m\].
    pub fn gradient(&self, x: u32, y: u32, z: u32) -> Vec3 {
        let d = self.grid.dims;
        let diff = |lo: f32, hi: f32, steps: u32| {
            if steps == 0 {
                0.0
            } else {
                (hi - lo) / (steps as f32 * self.grid.cell)
            }
        };
        let (xm, xp) = (x.saturating_sub(1), (x + 1).min(d.x - 1));
        let (ym, yp) = (y.saturating_sub(1), (y + 1).min(d.y - 1));
        let (zm, zp) = (z.saturating_sub(1), (z + 1).min(d.z - 1));
        Vec3::new(
            diff(self.at(xm, y, z), self.at(xp, y, z), xp - xm),
            diff(self.at(x, ym, z), self.at(x, yp, z), yp - ym),
            diff(self.at(x, y, zm), self.at(x, y, zp), zp - zm),
        )
    }
}

/// The first and last index of the points within `w` of coordinate `c` along an axis whose
/// point 0 lies at `origin`, with `n` points `1 / inv_cell` apart, clamped to the axis;
/// `None` when no point is that close. The GPU passes compute it in this expression order
/// (`points_within` of `shaders/shared/surface.wgsl`), so both pick the same points.
#[inline]
pub fn points_within(c: f32, w: f32, origin: f32, n: u32, inv_cell: f32) -> Option<(u32, u32)> {
    let lo = ((c - w - origin) * inv_cell).ceil().max(0.0);
    let hi = ((c + w - origin) * inv_cell).floor().min(n as f32 - 1.0);
    (lo <= hi).then_some((lo as u32, hi as u32))
}

/// Most z-planes of points that one parallel task fills (fewer where the grid is thin in z,
/// so that every thread has slabs to fill).
const SLAB: u32 = 4;

/// The summed metaball field Σ_j f(|x − x_j|/R) of `positions` at every point of `grid`,
/// unnormalised (`radius` = R \[m\]).
///
/// Each particle is splatted into the points within R of it. The grid is cut into slabs of
/// z-planes filled in parallel; each slab adds the particles that reach it in their input
/// order, so every point sums its particles in input order and the result is bitwise the
/// same for any number of threads.
pub fn metaball_field(positions: &[Vec3], grid: &SampleGrid, radius: f32) -> ScalarField {
    let mut values = vec![0.0f32; grid.len()];
    if grid.is_empty() {
        return ScalarField {
            grid: *grid,
            values,
        };
    }
    let d = grid.dims;
    let inv_cell = 1.0 / grid.cell;
    let range_within = |c: f32, w: f32, o: f32, n: u32| points_within(c, w, o, n, inv_cell);
    let range = |c: f32, o: f32, n: u32| range_within(c, radius, o, n);
    // Each slab's list holds its particles in input order, so the sum at every point adds
    // the same particles in the same order whatever the slab thickness.
    let slab_planes = (d.z / (4 * rayon::current_num_threads() as u32)).clamp(1, SLAB);
    let slabs = d.z.div_ceil(slab_planes) as usize;
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); slabs];
    for (i, p) in positions.iter().enumerate() {
        if let Some((z0, z1)) = range(p.z, grid.origin.z, d.z) {
            for list in &mut lists[(z0 / slab_planes) as usize..=(z1 / slab_planes) as usize] {
                list.push(i as u32);
            }
        }
    }
    let plane = d.x as usize * d.y as usize;
    let r2 = radius * radius;
    let inv_r = 1.0 / radius;
    values
        .par_chunks_mut(plane * slab_planes as usize)
        .zip(lists.par_iter())
        .enumerate()
        .for_each(|(s, (slab, list))| {
            let zs = s as u32 * slab_planes;
            let ze = (zs + slab_planes).min(d.z) - 1;
            for &i in list {
                let p = positions[i as usize];
                // (The x range is taken per row below, as the chord of the ball.)
                let (Some((y0, y1)), Some((z0, z1))) = (
                    range(p.y, grid.origin.y, d.y),
                    range(p.z, grid.origin.z, d.z),
                ) else {
                    continue;
                };
                for z in z0.max(zs)..=z1.min(ze) {
                    let dz = grid.origin.z + z as f32 * grid.cell - p.z;
                    let dz2 = dz * dz;
                    for y in y0..=y1 {
                        let dy = grid.origin.y + y as f32 * grid.cell - p.y;
                        let dyz2 = dy * dy + dz2;
                        if dyz2 >= r2 {
                            continue;
                        }
                        // Only the chord of the row inside the ball; s is clamped at 1, where
                        // f is exactly 0, so a point that rounding lets in adds nothing.
                        let Some((xa, xb)) =
                            range_within(p.x, (r2 - dyz2).sqrt(), grid.origin.x, d.x)
                        else {
                            continue;
                        };
                        let row = (z - zs) as usize * plane + y as usize * d.x as usize;
                        let out = &mut slab[row + xa as usize..=row + xb as usize];
                        for (k, v) in out.iter_mut().enumerate() {
                            let dx = grid.origin.x + (xa + k as u32) as f32 * grid.cell - p.x;
                            let s = ((dx * dx + dyz2).sqrt() * inv_r).min(1.0);
                            *v += metaball_unclamped(s);
                        }
                    }
                }
            }
        });
    ScalarField {
        grid: *grid,
        values,
    }
}

/// The summed field Σ_j a_j f(‖M_j (x − c_j)‖) of stretched metaballs ([`Ellipsoid`]) at
/// every point of `grid`, unnormalised ([`add_ellipsoids`] to zeros).
pub fn ellipsoid_field(ellipsoids: &[Ellipsoid], grid: &SampleGrid) -> ScalarField {
    let mut field = ScalarField {
        grid: *grid,
        values: vec![0.0f32; grid.len()],
    };
    add_ellipsoids(&mut field, ellipsoids);
    field
}

/// Adds the stretched metaballs to `field`, with [`metaball_field`]'s slabs and order (each
/// point adds its ellipsoids in input order, bitwise the same for any number of threads),
/// each splatted into the chord of every row of its bounding box that lies inside it.
pub fn add_ellipsoids(field: &mut ScalarField, ellipsoids: &[Ellipsoid]) {
    let grid = field.grid;
    if grid.is_empty() || ellipsoids.is_empty() {
        return;
    }
    let d = grid.dims;
    let inv_cell = 1.0 / grid.cell;
    let o = grid.origin;
    let range =
        |e: &Ellipsoid, a: usize| points_within(e.centre[a], e.reach[a], o[a], d[a], inv_cell);
    let slab_planes = (d.z / (4 * rayon::current_num_threads() as u32)).clamp(1, SLAB);
    let slabs = d.z.div_ceil(slab_planes) as usize;
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); slabs];
    for (i, e) in ellipsoids.iter().enumerate() {
        if let Some((z0, z1)) = range(e, 2) {
            for list in &mut lists[(z0 / slab_planes) as usize..=(z1 / slab_planes) as usize] {
                list.push(i as u32);
            }
        }
    }
    let plane = d.x as usize * d.y as usize;
    field
        .values
        .par_chunks_mut(plane * slab_planes as usize)
        .zip(lists.par_iter())
        .enumerate()
        .for_each(|(s, (slab, list))| {
            let zs = s as u32 * slab_planes;
            let ze = (zs + slab_planes).min(d.z) - 1;
            for &i in list {
                ellipsoid_points(
                    &ellipsoids[i as usize],
                    &grid,
                    Some((zs, ze)),
                    |x, y, z, w| {
                        slab[(z - zs) as usize * plane + y as usize * d.x as usize + x as usize] +=
                            w;
                    },
                );
            }
        });
}

impl ScalarField {
    /// The field at `p` \[m\] by trilinear interpolation of the 8 points around it (as marching
    /// cubes reads it along edges); 0 outside the grid.
    pub fn sample(&self, p: Vec3) -> f32 {
        let g = &self.grid;
        let u = (p - g.origin) / g.cell;
        let d = g.dims;
        if d.min_element() < 2 || u.min_element() < 0.0 || u.cmpgt((d - 1).as_vec3()).any() {
            return 0.0;
        }
        let i = u.floor().as_uvec3().min(d - 2);
        let t = u - i.as_vec3();
        let v = |dx: u32, dy: u32, dz: u32| self.at(i.x + dx, i.y + dy, i.z + dz);
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let x00 = lerp(v(0, 0, 0), v(1, 0, 0), t.x);
        let x10 = lerp(v(0, 1, 0), v(1, 1, 0), t.x);
        let x01 = lerp(v(0, 0, 1), v(1, 0, 1), t.x);
        let x11 = lerp(v(0, 1, 1), v(1, 1, 1), t.x);
        lerp(lerp(x00, x10, t.y), lerp(x01, x11, t.y), t.z)
    }
}

/// The fixed-point field holds up to this many times the plateau of the particle lattice
/// (the field inside the fluid): room for a fluid compressed 40-fold or particles piled up.
pub const FIELD_HEADROOM: f32 = 32.0;

/// The fixed-point scale for a plateau P: the largest power of two with
/// `FIELD_HEADROOM · P · scale ≤ 2³²`.
pub fn fixed_point_scale(plateau: f32) -> f32 {
    let max = (u32::MAX as f64 + 1.0) / (FIELD_HEADROOM as f64 * plateau.max(1.0) as f64);
    2f64.powi(max.log2().floor() as i32) as f32
}

/// The field of the active bricks as the GPU mesher sums it (its field stage, sph-wgpu
/// `surface::field`, `shaders/surface_field.wgsl`): one u32 per point of the active bricks
/// ([`ActiveBricks::index_of`]), each particle adding `round(f(s) · to_fixed)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BrickField {
    /// One fixed-point value per point of the active bricks.
    pub values: Vec<u32>,
    /// A sum passed 2³² (it wrapped; the GPU reports this instead of a mesh).
    pub overflow: bool,
}

/// The CPU twin of the GPU field stage: [`metaball_field`]'s ranges, chords and expression
/// order, summed as integers, so the result does not depend on the order of the particles.
pub fn brick_field(
    positions: &[Vec3],
    grid: &SampleGrid,
    radius: f32,
    bricks: &ActiveBricks,
    to_fixed: f32,
) -> BrickField {
    let mut field = BrickField {
        values: vec![0; bricks.points()],
        overflow: false,
    };
    let (d, o, c) = (grid.dims, grid.origin, grid.cell);
    let inv_cell = 1.0 / c;
    let (r2, inv_radius) = (radius * radius, 1.0 / radius);
    for p in positions {
        let (Some((y0, y1)), Some((z0, z1))) = (
            points_within(p.y, radius, o.y, d.y, inv_cell),
            points_within(p.z, radius, o.z, d.z, inv_cell),
        ) else {
            continue;
        };
        for z in z0..=z1 {
            let dz = o.z + z as f32 * c - p.z;
            let dz2 = dz * dz;
            for y in y0..=y1 {
                let dy = o.y + y as f32 * c - p.y;
                let dyz2 = dy * dy + dz2;
                if dyz2 >= r2 {
                    continue;
                }
                let Some((x0, x1)) = points_within(p.x, (r2 - dyz2).sqrt(), o.x, d.x, inv_cell)
                else {
                    continue;
                };
                for x in x0..=x1 {
                    let dx = o.x + x as f32 * c - p.x;
                    let s = ((dx * dx + dyz2).sqrt() * inv_radius).min(1.0);
                    // WGSL's round() takes ties to even.
                    let q = (metaball_unclamped(s) * to_fixed).round_ties_even() as u32;
                    let Some(i) = bricks.index_of(UVec3::new(x, y, z)).filter(|_| q > 0) else {
                        continue;
                    };
                    let (sum, wrapped) = field.values[i].overflowing_add(q);
                    field.values[i] = sum;
                    field.overflow |= wrapped;
                }
            }
        }
    }
    field
}

/// The GPU field stage's twin for stretched metaballs (`splat_ellipsoids` in
/// `shaders/surface_field.wgsl`): [`add_ellipsoids`]' ranges, chords and expression order,
/// each point adding `round(a · f(s) · to_fixed)` to a [`BrickField`] of zeros.
pub fn brick_ellipsoid_field(
    ellipsoids: &[Ellipsoid],
    grid: &SampleGrid,
    bricks: &ActiveBricks,
    to_fixed: f32,
) -> BrickField {
    let mut field = BrickField {
        values: vec![0; bricks.points()],
        overflow: false,
    };
    add_brick_ellipsoids(&mut field, ellipsoids, grid, bricks, to_fixed);
    field
}

/// Adds stretched metaballs to a fixed-point field as [`brick_ellipsoid_field`] does; one
/// of amplitude 0 (the keep step's particles that need no ball) adds nothing.
pub fn add_brick_ellipsoids(
    field: &mut BrickField,
    ellipsoids: &[Ellipsoid],
    grid: &SampleGrid,
    bricks: &ActiveBricks,
    to_fixed: f32,
) {
    for e in ellipsoids.iter().filter(|e| e.amplitude != 0.0) {
        ellipsoid_points(e, grid, None, |x, y, z, w| {
            let q = (w * to_fixed).round_ties_even() as u32;
            let Some(i) = bricks.index_of(UVec3::new(x, y, z)).filter(|_| q > 0) else {
                return;
            };
            let (sum, wrapped) = field.values[i].overflowing_add(q);
            field.values[i] = sum;
            field.overflow |= wrapped;
        });
    }
}

/// Calls `f(x, y, z, a · f(s))` for every grid point of `e`'s bounding box (its z-range
/// cut to `planes` where given) that lies on the chord of its row inside the ellipsoid,
/// in z, y, x order: the one walk of both the f32 and the fixed-point splat.
#[inline]
fn ellipsoid_points(
    e: &Ellipsoid,
    grid: &SampleGrid,
    planes: Option<(u32, u32)>,
    mut f: impl FnMut(u32, u32, u32, f32),
) {
    let (d, o, c) = (grid.dims, grid.origin, grid.cell);
    let inv_cell = 1.0 / c;
    let range = |a: usize| points_within(e.centre[a], e.reach[a], o[a], d[a], inv_cell);
    let (Some((y0, y1)), Some((z0, z1))) = (range(1), range(2)) else {
        return;
    };
    let (z0, z1) = planes.map_or((z0, z1), |(zs, ze)| (z0.max(zs), z1.min(ze)));
    let p = Vec3::from_array(e.centre);
    for z in z0..=z1 {
        let dz = o.z + z as f32 * c - p.z;
        for y in y0..=y1 {
            let dy = o.y + y as f32 * c - p.y;
            // Only the chord of the row inside the ellipsoid: the roots of
            // A dx² + 2 b dx + C = 1.
            let (qa, qb, qc) = e.row(dy, dz);
            let disc = qb * qb - qa * (qc - 1.0);
            if disc <= 0.0 {
                continue;
            }
            let (mid, half) = (p.x - qb / qa, disc.sqrt() / qa);
            let Some((xa, xb)) = points_within(mid, half, o.x, d.x, inv_cell) else {
                continue;
            };
            for x in xa..=xb {
                let dx = o.x + x as f32 * c - p.x;
                // s is clamped at 1, where f is exactly 0, so a point that rounding lets in
                // adds nothing.
                let s = ((qa * dx + 2.0 * qb) * dx + qc).max(0.0).sqrt().min(1.0);
                f(x, y, z, e.amplitude * metaball_unclamped(s));
            }
        }
    }
}

impl BrickField {
    /// The field at grid point `g` in raw units (0 outside the active bricks), as the cell
    /// and keep passes read it: `value · from_fixed`.
    pub fn at(&self, bricks: &ActiveBricks, g: UVec3, from_fixed: f32) -> f32 {
        bricks
            .index_of(g)
            .map_or(0.0, |i| self.values[i] as f32 * from_fixed)
    }

    /// [`ScalarField::sample`] of this field: the trilinear interpolation at `p` \[m\] of
    /// the 8 points around it, in the same expression order; 0 outside the grid.
    pub fn sample(
        &self,
        grid: &SampleGrid,
        bricks: &ActiveBricks,
        from_fixed: f32,
        p: Vec3,
    ) -> f32 {
        let u = (p - grid.origin) / grid.cell;
        let d = grid.dims;
        if d.min_element() < 2 || u.min_element() < 0.0 || u.cmpgt((d - 1).as_vec3()).any() {
            return 0.0;
        }
        let i = u.floor().as_uvec3().min(d - 2);
        let t = u - i.as_vec3();
        let v = |dx: u32, dy: u32, dz: u32| self.at(bricks, i + UVec3::new(dx, dy, dz), from_fixed);
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let x00 = lerp(v(0, 0, 0), v(1, 0, 0), t.x);
        let x10 = lerp(v(0, 1, 0), v(1, 1, 0), t.x);
        let x01 = lerp(v(0, 0, 1), v(1, 0, 1), t.x);
        let x11 = lerp(v(0, 1, 1), v(1, 1, 1), t.x);
        lerp(lerp(x00, x10, t.y), lerp(x01, x11, t.y), t.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloff_is_smooth_and_half_at_half() {
        assert_eq!(metaball(0.0), 1.0);
        assert_eq!(metaball(0.5), 0.5);
        assert_eq!(metaball(1.0), 0.0);
        assert_eq!(metaball_unclamped(1.0), 0.0);
        assert!(metaball(0.999).abs() < 1e-6);
        // f(s) + f(1 − s) = 1 (odd symmetry about s = ½).
        for i in 0..=100 {
            let s = i as f32 / 100.0;
            assert!(
                (metaball(s) + metaball(1.0 - s) - 1.0).abs() < 1e-6,
                "s={s}"
            );
        }
    }

    #[test]
    fn plateau_tends_to_the_continuum_value() {
        let cont = |r: f64| 4.0 * std::f64::consts::PI * 5.0 / 84.0 * r * r * r;
        for (ratio, tol) in [(2.0, 0.02), (3.0, 0.005), (6.0, 0.001)] {
            let p = lattice_plateau(ratio);
            assert!((p / cont(ratio) - 1.0).abs() < tol, "ratio {ratio}: {p}");
        }
        // One lattice site inside the support: only the particle itself counts.
        assert_eq!(lattice_plateau(0.9), 1.0);
    }

    #[test]
    fn grid_is_aligned_and_padded() {
        let pos = [Vec3::new(0.013, -0.2, 1.0), Vec3::new(0.05, -0.1, 1.02)];
        let (r, c) = (0.02, 0.005);
        let g = SampleGrid::around(&pos, r, c).unwrap();
        let o = g.origin / c;
        assert!((o - o.round()).abs().max_element() < 1e-3, "origin {o}");
        let last = g.point(g.dims.x - 1, g.dims.y - 1, g.dims.z - 1);
        for p in pos {
            assert!((p - g.origin).min_element() >= r + c - 1e-5);
            assert!((last - p).min_element() >= r + c - 1e-5);
        }
        assert!(SampleGrid::around(&[], r, c).is_none());
    }

    #[test]
    fn splat_matches_direct_sum_and_is_deterministic() {
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let pos: Vec<Vec3> = (0..300)
            .map(|_| Vec3::new(rnd(), rnd() * 0.5, rnd() * 0.7))
            .collect();
        let r = 0.12;
        let g = SampleGrid::around(&pos, r, 0.03).unwrap();
        let f = metaball_field(&pos, &g, r);
        for z in (0..g.dims.z).step_by(3) {
            for y in (0..g.dims.y).step_by(2) {
                for x in 0..g.dims.x {
                    let q = g.point(x, y, z);
                    let direct: f32 = pos.iter().map(|p| metaball(q.distance(*p) / r)).sum();
                    let v = f.at(x, y, z);
                    assert!(
                        (v - direct).abs() < 1e-4 * direct.max(1.0),
                        "{v} vs {direct}"
                    );
                }
            }
        }
        // 1, 3 and 9 threads cut the grid into slabs of 4, 2 and 1 planes.
        for threads in [1, 3, 9] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let other = pool.install(|| metaball_field(&pos, &g, r));
            assert!(other == f, "{threads} threads give another field");
        }
    }
}
