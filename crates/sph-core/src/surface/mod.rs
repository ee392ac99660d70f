//! Surface reconstruction: the CPU reference of the fluid's surface mesh.
//!
//! The original program's method, made exact and closed:
//!
//! 1. **Field** ([`field`]). Every particle contributes the metaball falloff
//!    f(s) = 1 − 6s⁵ + 15s⁴ − 10s³, s = r/R, within its influence radius R (larger than the
//!    SPH support h, so the surface is smooth rather than a heap of balls). The sum is sampled
//!    on a grid of cell size c over the particles' bounding box, padded by R and one cell so
//!    that at least one layer of empty points surrounds the fluid: the mesh is closed, also
//!    where the fluid touches a wall. Each particle is splatted only into the points within R.
//! 2. **Normalisation.** The field is read relative to its plateau P = Σ f(|x_j|/R) over an
//!    infinite lattice of the particle spacing Δx ([`field::lattice_plateau`]): the interior of
//!    the fluid reads 1 and a flat free surface, half a spacing beyond the outermost particles
//!    (where each particle's Δx³ of volume ends), reads ½. So [`SurfaceParams::iso`] = ½
//!    gives a mesh whose volume is that of the fluid, N·m/ρ0, up to the rounding of edges and
//!    corners (a loss of order R²/L² for a block of side L). In practice the raw field is
//!    contoured at iso·P.
//! 3. **Marching cubes** ([`marching`]) with the full 256-case table ([`tables`]), one vertex
//!    per crossed grid edge shared by the cells around it (welded), normals −∇f from central
//!    differences, triangles counter-clockwise seen from outside.
//!
//! A consequence of the normalisation: with the same sphere for every particle
//! ([`SurfaceKernel::Isotropic`]) a particle with few neighbours does not reach iso·P (an
//! isolated particle peaks at 1/P = 0.086 of the plateau at R = 2.5Δx, P = 11.6), so single
//! flying droplets and sheets one particle thick leave no surface: 9.9% of the default dam
//! break's particles lie outside its mesh at frame 30. [`SurfaceKernel::Anisotropic`]
//! ([`anisotropy`], Yu & Turk 2013; the default of `sph mesh`) stretches each particle's
//! metaball along its neighbours and lifts every particle left below the iso value: none
//! lies outside at frames 0, 15, 22 and 30, the volume stays within 3% and flat faces stay
//! flat.
//!
//! ## Accuracy (the tests in `tests.rs`)
//!
//! * One metaball contoured at ½ of its raw field is a sphere of radius R/2; the mesh's
//!   volume error is −14.8%, −3.7%, −0.93%, −0.23% at 2, 4, 8, 16 cells per sphere radius
//!   (marching cubes cuts the convex surface's chords); the normals' worst n·r̂ is 0.9994 at
//!   2 cells per radius and above 0.9999 from 4.
//! * A jittered lattice block of 24³ particles at the defaults: +2.4% against N·m/ρ0
//!   (+1.9% after settling 0.3 s under gravity). N·m/ρ0 = N·Δx³/S is smaller than the
//!   N·Δx³ that the lattice fills by the kernel's lattice sum S (1.034 for Wendland C2 at
//!   h = 2Δx); the mesh encloses about N·Δx³ less the rounding of its edges and corners.
//!   Iso 0.55 meets N·m/ρ0 within 0.2% for that block.
//! * Random noise fields and random particle clouds, full of ambiguous faces, give closed,
//!   consistently oriented manifolds.
//! * The anisotropic kernel: the same block +2.3%, the built-in dam break and drop +1.5% and
//!   +2.7% (isotropic +0.8%, +2.7%), every particle enclosed; a slab's top face as flat as
//!   the isotropic one's (within ±0.07 Δx, half a spacing above the top layer); a sheet one
//!   particle thick and a lone droplet closed around every particle (the isotropic kernel
//!   loses both).
//!
//! ## For a GPU twin
//!
//! Everything needed to reproduce the mesh exactly up to float rounding: the grid of
//! [`surface_grid`] (origin a multiple of the cell, padding [`SurfaceParams::reach`] + one
//! cell), the raw iso value [`SurfaceParams::raw_iso`], points with f ≥ iso inside, case bit
//! i set when corner i of [`tables::CORNERS`] is outside, one vertex per crossed grid edge,
//! vertices ordered by the key `3 · point index + axis` and triangles by cell index (z
//! slowest), as listed in [`tables::TRIANGLES`]. Vertex and triangle counts then match
//! exactly unless a field value lies within rounding of the iso value.
//!
//! The GPU mesher (sph-wgpu `surface`) works in stages whose CPU twins are here, each taking
//! and returning the buffers of its GPU stage, so that a test holds the GPU to them stage by
//! stage: [`bounds`] (the particles' box as order keys), for the anisotropic kernel
//! [`NeighbourCells`] and [`ellipsoids`] (the same f32 arithmetic in the same order: the
//! ellipsoids agree bit for bit), [`bricks`] (the active bricks and their slots),
//! [`field::brick_field`] or [`brick_ellipsoid_field`] with [`brick_keep`] and
//! [`add_brick_ellipsoids`] (the field of the active bricks in fixed point) and [`cells`]
//! (each point's case and crossed edges, the counts per group). Emission's twin is
//! [`marching_cubes`] itself, which orders the vertices by point index instead. The
//! fixed-point field rounds each contribution, so the anisotropic kernel's keep step reads
//! values a rounding apart from the f32 field's: its GPU mesh matches [`reconstruct`]'s in
//! triangle count and volume within 0.5% (tested), not bit for bit.
//!
//! ```
//! use glam::Vec3;
//! use sph_core::surface::{reconstruct, SurfaceParams};
//! let dx = 0.01;
//! let cube: Vec<Vec3> = (0..1000)
//!     .map(|i| Vec3::new((i % 10) as f32, (i / 10 % 10) as f32, (i / 100) as f32) * dx)
//!     .collect();
//! let mesh = reconstruct(&cube, dx, &SurfaceParams::default()).unwrap();
//! assert!(mesh.is_closed_manifold());
//! assert_eq!(mesh.euler_characteristic(), 2);
//! let fluid = 1000.0 * (dx as f64).powi(3);
//! assert!((mesh.volume() / fluid - 1.0).abs() < 0.1);
//! ```

pub mod anisotropy;
pub mod bounds;
pub mod bricks;
pub mod cells;
pub mod enclosure;
pub mod field;
pub mod marching;
pub mod mesh;
pub mod samples;
pub mod tables;

#[cfg(test)]
mod tests;

pub use anisotropy::{
    brick_keep, bulk_spread, ellipsoids, keep_particles, AnisotropyParams, Ellipsoid,
    NeighbourCells, NeighbourGrid, SurfaceKernel,
};
pub use bricks::ActiveBricks;
pub use enclosure::{enclosure, Enclosure};
pub use field::{
    add_brick_ellipsoids, add_ellipsoids, brick_ellipsoid_field, brick_field, ellipsoid_field,
    fixed_point_scale, lattice_plateau, metaball, metaball_field, points_within, BrickField,
    SampleGrid, ScalarField, FIELD_HEADROOM,
};
pub use marching::marching_cubes;
pub use mesh::{Mesh, MeshDefect};

use glam::{UVec3, Vec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Most grid points [`reconstruct`] samples (2³⁰, 4 GiB of field values).
pub const MAX_GRID_POINTS: u64 = 1 << 30;

/// Settings of the surface reconstruction. Lengths are in units of the particle spacing Δx
/// (the spacing of the initial lattice, `SimParams::spacing`), so one setting suits every
/// resolution of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurfaceParams {
    /// Influence radius R of each particle \[Δx\]. Default 2.5 (larger than the usual
    /// h = 2Δx). Allowed 1–16. Larger is smoother but rounds edges and corners more (a
    /// block 24Δx across encloses 0.7% less at R = 3 than at 2.5) and costs ∝ (R/c)³ per
    /// particle; below 2 the surface shows the particles as bumps.
    pub radius: f32,
    /// Edge length c of the sampling grid's cells \[Δx\]. Default 0.5. At most radius/2 and at
    /// least radius/64. Time and memory grow as 1/c³; the volume error of marching cubes
    /// falls about as c².
    pub cell: f32,
    /// Iso value of the normalised field (1 in the bulk of the fluid) \[dimensionless\].
    /// Default 0.5: a flat surface lies half a spacing beyond its outermost particles and the
    /// mesh encloses the fluid's volume. Allowed (0, 1); higher values shrink the mesh.
    pub iso: f32,
    /// Each particle's metaball: the sphere of radius R, or stretched along its neighbours
    /// ([`SurfaceKernel`], whose docs say which is the default where).
    pub kernel: SurfaceKernel,
    /// The anisotropic kernels' settings (unused by the isotropic kernel).
    pub anisotropy: AnisotropyParams,
}

impl Default for SurfaceParams {
    fn default() -> Self {
        Self {
            radius: 2.5,
            cell: 0.5,
            iso: 0.5,
            kernel: SurfaceKernel::default(),
            anisotropy: AnisotropyParams::default(),
        }
    }
}

/// A reconstruction that cannot be done.
#[derive(Debug, Error, PartialEq)]
pub enum SurfaceError {
    /// A parameter that is NaN or infinite.
    #[error("surface parameter `{field}` is not finite ({value})")]
    NonFinite {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f32,
    },
    /// A parameter outside its range.
    #[error("surface parameter `{field}` = {value} is outside {range}")]
    OutOfRange {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f32,
        /// The allowed range, as text.
        range: &'static str,
    },
    /// The cell too large or too small for the radius.
    #[error("surface cell = {cell} spacings must lie within radius/64 ..= radius/2 = {min} ..= {max} for radius = {radius}")]
    CellForRadius {
        /// The cell edge, in particle spacings.
        cell: f32,
        /// The particle radius, in spacings.
        radius: f32,
        /// The smallest cell allowed.
        min: f32,
        /// The largest cell allowed.
        max: f32,
    },
    /// The particle spacing is not a positive finite length.
    #[error("particle spacing must be a finite length > 0 m, got {0}")]
    Spacing(f32),
    /// A particle position that is NaN or infinite.
    #[error("particle {index} has a non-finite position {pos:?}")]
    NonFiniteParticle {
        /// The particle's index.
        index: usize,
        /// Its position.
        pos: Vec3,
    },
    /// The sampling grid would be too large.
    #[error("the surface grid would have {dims} = {points} points, more than {max}: raise `cell` or mesh a smaller region")]
    GridTooLarge {
        /// Grid points per axis.
        dims: UVec3,
        /// Grid points in all.
        points: u64,
        /// The most allowed.
        max: u64,
    },
}

impl SurfaceParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let a = &self.anisotropy;
        for (field, value) in [
            ("radius", self.radius),
            ("cell", self.cell),
            ("iso", self.iso),
            ("anisotropy.max_ratio", a.max_ratio),
            ("anisotropy.isolated", a.isolated),
            ("anisotropy.max_stretch", a.max_stretch),
            ("anisotropy.smoothing", a.smoothing),
            ("anisotropy.keep", a.keep),
        ] {
            if !value.is_finite() {
                return Err(SurfaceError::NonFinite { field, value });
            }
        }
        if !(1.0..=16.0).contains(&self.radius) {
            return Err(SurfaceError::OutOfRange {
                field: "radius",
                value: self.radius,
                range: "[1, 16] particle spacings",
            });
        }
        let (min, max) = (self.radius / 64.0, self.radius / 2.0);
        if !(min..=max).contains(&self.cell) {
            return Err(SurfaceError::CellForRadius {
                cell: self.cell,
                radius: self.radius,
                min,
                max,
            });
        }
        if !(self.iso > 0.0 && self.iso < 1.0) {
            return Err(SurfaceError::OutOfRange {
                field: "iso",
                value: self.iso,
                range: "(0, 1)",
            });
        }
        for (field, value, lo, hi, range) in [
            ("anisotropy.max_ratio", a.max_ratio, 1.0, 16.0, "[1, 16]"),
            ("anisotropy.isolated", a.isolated, 0.1, 1.0, "[0.1, 1]"),
            ("anisotropy.max_stretch", a.max_stretch, 1.0, 4.0, "[1, 4]"),
            ("anisotropy.smoothing", a.smoothing, 0.0, 1.0, "[0, 1]"),
            (
                "anisotropy.min_neighbours",
                a.min_neighbours as f32,
                1.0,
                64.0,
                "[1, 64]",
            ),
        ] {
            if !(lo..=hi).contains(&value) {
                return Err(SurfaceError::OutOfRange {
                    field,
                    value,
                    range,
                });
            }
        }
        if a.keep != 0.0 && !(1.0..=4.0).contains(&a.keep) {
            return Err(SurfaceError::OutOfRange {
                field: "anisotropy.keep",
                value: a.keep,
                range: "0 (off) or [1, 4]",
            });
        }
        Ok(())
    }

    /// The farthest a particle's metaball reaches from the particle, in particle spacings:
    /// R, or R·(σ_max + λ) for anisotropic kernels (an ellipsoid reaches R·σ_max from its
    /// centre, which the smoothing moves less than λR). The sampling grid is padded by it,
    /// so its outer layers read 0 and the mesh is closed; the GPU's active bricks are the
    /// bricks within it of a particle.
    pub fn reach(&self) -> f32 {
        match self.kernel {
            SurfaceKernel::Isotropic => self.radius,
            SurfaceKernel::Anisotropic => {
                self.radius * (self.anisotropy.max_stretch + self.anisotropy.smoothing)
            }
        }
    }

    /// The largest field value one particle's metaball can add, in raw units: 1, or
    /// 1/k_n³ for anisotropic kernels (a lone particle's ball). The fixed-point field of the
    /// GPU mesher leaves room for [`FIELD_HEADROOM`] times this or the plateau, the larger.
    pub fn peak(&self) -> f32 {
        match self.kernel {
            SurfaceKernel::Isotropic => 1.0,
            SurfaceKernel::Anisotropic => 1.0 / self.anisotropy.isolated.powi(3),
        }
    }

    /// The fixed-point scale of the GPU mesher's field ([`fixed_point_scale`] of the
    /// plateau or the [`peak`](Self::peak), the larger).
    pub fn to_fixed(&self) -> f32 {
        fixed_point_scale(self.plateau().max(self.peak()))
    }

    /// Plateau of the raw field, P = Σ f(|x_j|/R) over the lattice of spacing Δx.
    pub fn plateau(&self) -> f32 {
        lattice_plateau(self.radius as f64) as f32
    }

    /// The value at which the raw (unnormalised) field is contoured: iso·P.
    pub fn raw_iso(&self) -> f32 {
        self.iso * self.plateau()
    }
}

/// The sampling grid [`reconstruct`] uses for these particles (`None` when there is none),
/// with every check it makes.
pub fn surface_grid(
    positions: &[Vec3],
    spacing: f32,
    params: &SurfaceParams,
) -> Result<Option<SampleGrid>, SurfaceError> {
    params.validate()?;
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(SurfaceError::Spacing(spacing));
    }
    if let Some(index) = positions.iter().position(|p| !p.is_finite()) {
        return Err(SurfaceError::NonFiniteParticle {
            index,
            pos: positions[index],
        });
    }
    let Some(grid) = SampleGrid::around(positions, params.reach() * spacing, params.cell * spacing)
    else {
        return Ok(None);
    };
    let d = grid.dims.as_u64vec3();
    let points = d.x.saturating_mul(d.y).saturating_mul(d.z);
    if points > MAX_GRID_POINTS {
        return Err(SurfaceError::GridTooLarge {
            dims: grid.dims,
            points,
            max: MAX_GRID_POINTS,
        });
    }
    Ok(Some(grid))
}

/// The surface mesh of the fluid whose particles are at `positions` \[m\], for particles of
/// lattice spacing `spacing` \[m\]. No particle gives an empty mesh.
///
/// The mesh is closed, welded and oriented outward wherever the fluid is (it does not
/// depend on the box walls); it is the same for any number of threads.
pub fn reconstruct(
    positions: &[Vec3],
    spacing: f32,
    params: &SurfaceParams,
) -> Result<Mesh, SurfaceError> {
    let Some(grid) = surface_grid(positions, spacing, params)? else {
        return Ok(Mesh::default());
    };
    let radius = params.radius * spacing;
    let field = match params.kernel {
        SurfaceKernel::Isotropic => metaball_field(positions, &grid, radius),
        SurfaceKernel::Anisotropic => {
            let a = &params.anisotropy;
            let e = ellipsoids(positions, spacing, radius, a);
            let mut field = ellipsoid_field(&e, &grid);
            if a.keep > 0.0 {
                let floor = a.keep * params.raw_iso();
                let extra = keep_particles(&field, positions, radius, floor, a);
                add_ellipsoids(&mut field, &extra);
            }
            field
        }
    };
    Ok(marching_cubes(&field, params.raw_iso()))
}
