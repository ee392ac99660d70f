//! Classification of the active bricks' points: the CPU twin of the GPU mesher's cell stage
//! (sph-wgpu `surface::cells`, `shaders/surface_cells.wgsl`).
//!
//! Every point counts its crossed edges (+x, +y, +z: one vertex each) and its cell's
//! triangles (the cell whose lowest corner it is), with [`super::marching_cubes`]'s inside
//! test (f ≥ iso) and case bits (bit k set when corner k of [`CORNERS`] is outside). The
//! counts are summed per group of consecutive points; the GPU scans only these group sums,
//! and emission scans a group's points again. Integer work on the fixed-point field, so the
//! twin and the GPU agree exactly given the same field.

use super::bricks::ActiveBricks;
use super::field::SampleGrid;
use super::tables::{CORNERS, TRIANGLES};
use glam::UVec3;

/// The bits of a point's info word that hold its cell's case (WGSL `POINT_CASE_MASK`).
pub const POINT_CASE_MASK: u32 = 0xff;
/// The bit of a point's info word where its crossed edges start, one bit an axis (WGSL
/// `POINT_EDGES`).
pub const POINT_EDGES: u32 = 8;

/// What the cell stage leaves in its buffers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CellCounts {
    /// Per point of the active bricks: its cell's case (bits [`POINT_CASE_MASK`], 0 where it
    /// has no cell) and its crossed edges (bit [`POINT_EDGES`] + axis).
    pub point_info: Vec<u32>,
    /// Per group of points, its vertices and its triangles, with one entry more, 0 (the GPU
    /// scans them into each group's first vertex and triangle, and the last entry into the
    /// totals).
    pub group_vertices: Vec<u32>,
    /// The same for triangles.
    pub group_triangles: Vec<u32>,
}

/// The triangles of a marching cubes case.
pub fn case_triangles(case: usize) -> u32 {
    TRIANGLES[case].iter().take_while(|&&e| e >= 0).count() as u32 / 3
}

/// The sampled field as the cell and emission stages read it: the fixed-point values of the
/// active bricks, 0 elsewhere (no particle reaches there).
pub struct FieldView<'a> {
    /// The sampling grid.
    pub grid: &'a SampleGrid,
    /// The active bricks whose values are held.
    pub bricks: &'a ActiveBricks,
    /// One fixed-point value per point of the active bricks.
    pub values: &'a [u32],
    /// 1 / the fixed-point scale.
    pub from_fixed: f32,
    /// The raw iso value.
    pub iso: f32,
}

impl FieldView<'_> {
    /// The raw field at grid point `g`.
    pub fn at(&self, g: UVec3) -> f32 {
        self.bricks
            .index_of(g)
            .map_or(0.0, |i| self.values[i] as f32 * self.from_fixed)
    }

    /// Whether grid point `g` is inside the surface (its field at or above the iso value).
    pub fn inside(&self, g: UVec3) -> bool {
        self.at(g) >= self.iso
    }

    /// The crossed edges (bit axis) of grid point `g`: those whose far end is on the grid
    /// and on the other side of the iso value.
    pub fn crossed_edges(&self, g: UVec3) -> u32 {
        let here = self.inside(g);
        (0..3)
            .filter(|&a| {
                let mut q = g;
                q[a] += 1;
                q[a] < self.grid.dims[a] && self.inside(q) != here
            })
            .fold(0, |bits, a| bits | 1 << a)
    }

    /// The case of the cell whose lowest point is `g`.
    pub fn cell_case(&self, g: UVec3) -> u32 {
        CORNERS
            .iter()
            .enumerate()
            .filter(|(_, c)| !self.inside(g + UVec3::from_array(**c)))
            .fold(0, |case, (k, _)| case | 1 << k)
    }
}

/// The CPU twin of the GPU `classify`: every point's info and the counts of every group of
/// `group` points.
pub fn classify(field: &FieldView<'_>, group: u32) -> CellCounts {
    let points = field.bricks.points();
    let groups = points.div_ceil(group as usize);
    let mut out = CellCounts {
        point_info: vec![0; points],
        group_vertices: vec![0; groups + 1],
        group_triangles: vec![0; groups + 1],
    };
    for i in 0..points {
        let Some(g) = field.bricks.point(i, field.grid) else {
            continue;
        };
        let edges = field.crossed_edges(g);
        let mut info = edges << POINT_EDGES;
        let mut triangles = 0;
        if (g + UVec3::ONE).cmplt(field.grid.dims).all() {
            let case = field.cell_case(g);
            triangles = case_triangles(case as usize);
            info |= case;
        }
        out.point_info[i] = info;
        out.group_vertices[i / group as usize] += edges.count_ones();
        out.group_triangles[i / group as usize] += triangles;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::field::{brick_field, fixed_point_scale, metaball_field, ScalarField};
    use crate::surface::samples::block;
    use crate::surface::{marching_cubes, surface_grid, SurfaceParams};

    /// The twins chained on the CPU (active bricks, fixed-point field, cells) count the
    /// vertices and triangles that `marching_cubes` emits from the same field; the
    /// fixed-point field is the float one up to its rounding.
    #[test]
    fn chained_twins_count_what_marching_cubes_emits() {
        let (mut pos, sim) = block(9, 2.0);
        // A drop off one side, so that some bricks stay inactive.
        pos.extend((0..40).map(|i| {
            let k = i as f32;
            glam::Vec3::new(0.08 + 0.001 * (k % 3.0), 0.01 + 0.0007 * k, 0.02)
        }));
        let params = SurfaceParams::default();
        let grid = surface_grid(&pos, sim.spacing, &params).unwrap().unwrap();
        let radius = params.radius * sim.spacing;
        let bricks = ActiveBricks::of(&pos, &grid, radius);
        assert!(bricks.brick_map.contains(&super::super::bricks::NO_SLOT));
        let to_fixed = fixed_point_scale(params.plateau());
        let fixed = brick_field(&pos, &grid, radius, &bricks, to_fixed);
        let float = metaball_field(&pos, &grid, radius);
        let mut values = vec![0.0f32; grid.len()];
        for (i, &v) in fixed.values.iter().enumerate() {
            if let Some(g) = bricks.point(i, &grid) {
                let k = grid.index(g.x, g.y, g.z);
                values[k] = v as f32 / to_fixed;
                assert!((values[k] - float.values[k]).abs() <= 1e-5 * float.values[k].max(1.0));
            }
        }
        let view = FieldView {
            grid: &grid,
            bricks: &bricks,
            values: &fixed.values,
            from_fixed: 1.0 / to_fixed,
            iso: params.raw_iso(),
        };
        let counts = classify(&view, 256);
        let mesh = marching_cubes(&ScalarField { grid, values }, params.raw_iso());
        assert!(mesh.triangle_count() > 1000);
        let total = |v: &[u32]| v.iter().sum::<u32>() as usize;
        assert_eq!(total(&counts.group_vertices), mesh.positions.len());
        assert_eq!(total(&counts.group_triangles), mesh.triangle_count());
        assert_eq!(counts.group_vertices.last(), Some(&0));
    }
}
