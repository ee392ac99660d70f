//! Rust twins of the structs the shaders share (`shaders/shared/common.wgsl`,
//! `shaders/diagnostics.wgsl`). `tests/layout.rs` checks each against naga's layout of the
//! shader, so a field added on one side only fails a test.

use bytemuck::{Pod, Zeroable};
use encase::ShaderType;
use glam::{UVec3, Vec3};
use sph_core::grid::Grid;
use sph_core::reference::Constants;
use sph_core::{Derived, Formulation, SimParams};

/// `GpuParams::formulation` of [`Formulation::Consistent`] (WGSL `FORMULATION_CONSISTENT`).
pub const FORMULATION_CONSISTENT: u32 = 0;
/// `GpuParams::formulation` of [`Formulation::Classic`] (WGSL `FORMULATION_CLASSIC`).
pub const FORMULATION_CLASSIC: u32 = 1;

/// The uniform parameter block of every pass (WGSL `Params`). Laid out for WGSL by encase
/// ([`GpuParams::to_bytes`]), so the struct needs no hand padding.
#[derive(Clone, Copy, Debug, Default, PartialEq, ShaderType)]
pub struct GpuParams {
    /// Lower corner of the box \[m\].
    pub box_min: Vec3,
    /// Support radius h \[m\].
    pub h: f32,
    /// Upper corner of the box \[m\].
    pub box_max: Vec3,
    /// h² \[m²\].
    pub h2: f32,
    /// Gravity \[m/s²\].
    pub gravity: Vec3,
    /// Particle mass \[kg\].
    pub mass: f32,
    /// Lower corner of the neighbour grid \[m\].
    pub grid_origin: Vec3,
    /// Edge of a grid cell \[m\] (h).
    pub cell: f32,
    /// Cells per axis.
    pub grid_dims: UVec3,
    /// Buckets in all: the length of the per-cell arrays (`Grid::num_cells`).
    pub num_cells: u32,
    /// Particles.
    pub num_particles: u32,
    /// [`FORMULATION_CONSISTENT`] or [`FORMULATION_CLASSIC`].
    pub formulation: u32,
    /// 1 when negative pressures are clamped to 0.
    pub clamp_pressure: u32,
    /// 1 when the mirror walls enter density and forces.
    pub wall_correction: u32,
    /// Rest density ρ0 \[kg/m³\].
    pub rest_density: f32,
    /// Equation-of-state stiffness k \[m²/s²\].
    pub stiffness: f32,
    /// Coefficient of restitution at the walls.
    pub restitution: f32,
    /// Time step \[s\].
    pub dt: f32,
    /// The density kernel's coefficient (see `sph_core::kernels::Kernels`).
    pub density_coef: f32,
    /// The pressure gradient kernel's coefficient, with the gradient correction.
    pub gradient_coef: f32,
    /// m μ 45/(π h⁶), the viscosity term's coefficient.
    pub viscosity_coef: f32,
    /// Δt/2 \[s\] (the leapfrog's half kick).
    pub half_dt: f32,
    /// Particle spacing Δx \[m\].
    pub spacing: f32,
    /// 1 for no-slip walls, 0 for free-slip.
    pub no_slip: u32,
    /// k/κ: the elastic energy's stiffness, κ the gradient correction (diagnostics only).
    pub energy_stiffness: f32,
    /// Bucket blocks of the grid (`Grid::columns`): `grid_dims.x·grid_dims.y` when dense.
    pub grid_columns: u32,
    /// Cells along z in a block (`Grid::slab`): `grid_dims.z` when dense.
    pub grid_slab: u32,
}

impl GpuParams {
    /// The block for `n` particles. The kernel constants come from the CPU reference's
    /// [`Constants`], so both sides use bitwise the same values.
    pub fn new(params: &SimParams, derived: &Derived, grid: &Grid, n: u32) -> Self {
        let c = Constants::new(params, derived.mass);
        Self {
            box_min: params.box_min,
            h: c.kernels.h,
            box_max: params.box_max,
            h2: c.kernels.h2,
            gravity: params.gravity,
            mass: c.mass,
            grid_origin: grid.origin,
            cell: grid.cell,
            grid_dims: grid.dims,
            num_cells: grid.num_cells() as u32,
            num_particles: n,
            formulation: match params.formulation {
                Formulation::Consistent => FORMULATION_CONSISTENT,
                Formulation::Classic => FORMULATION_CLASSIC,
            },
            clamp_pressure: params.clamp_pressure as u32,
            wall_correction: params.wall_correction as u32,
            rest_density: c.rest_density,
            stiffness: c.stiffness,
            restitution: c.restitution,
            dt: derived.dt,
            density_coef: c.kernels.density_coef,
            gradient_coef: c.kernels.gradient_coef,
            viscosity_coef: c.viscosity_coef,
            half_dt: 0.5 * derived.dt,
            spacing: params.spacing,
            no_slip: c.no_slip as u32,
            energy_stiffness: (params.stiffness as f64 / params.gradient_correction() as f64)
                as f32,
            grid_columns: grid.columns,
            grid_slab: grid.slab,
        }
    }

    /// The block as the uniform buffer holds it (WGSL's uniform layout, by encase).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut buffer = encase::UniformBuffer::new(Vec::new());
        buffer
            .write(self)
            .expect("a fixed-size block always fits a growable buffer");
        buffer.into_inner()
    }
}

/// One particle as the GPU stores it (WGSL `Particle`), 48 bytes. The position comes first,
/// so a renderer binds [`crate::Simulation::particle_buffer`] as an instance buffer with a
/// `Float32x3` attribute at offset 0 and a stride of `size_of::<GpuParticle>()`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuParticle {
    /// Position x^n \[m\].
    pub pos: [f32; 3],
    /// Index of the particle in the scene.
    pub id: u32,
    /// Half-step velocity v^{n−½} \[m/s\].
    pub vel: [f32; 3],
    /// Density ρ^n \[kg/m³\].
    pub density: f32,
    /// Acceleration a^n \[m/s²\].
    pub acc: [f32; 3],
    /// Pressure p^n \[Pa\].
    pub pressure: f32,
}

impl GpuParticle {
    /// A particle at `pos` moving at `vel`, with index `id`.
    pub fn new(pos: Vec3, vel: Vec3, id: u32) -> Self {
        Self {
            pos: pos.to_array(),
            id,
            vel: vel.to_array(),
            ..Self::default()
        }
    }
}

/// Bytes of one element of each array of the split sorted copy (WGSL `sorted_pos` and
/// `sorted_vel`, `array<vec4<f32>>`; checked against every shader that binds them by
/// `tests/layout.rs`).
pub const SORTED_VEC4_BYTES: u64 = 16;

impl GpuParticle {
    /// The particle's two elements in the split sorted copy: `sorted_pos` (x, ρ) and
    /// `sorted_vel` (v, the id's bits), as `reorder.wgsl` writes them.
    pub fn to_sorted(&self) -> ([f32; 4], [f32; 4]) {
        let [x, y, z] = self.pos;
        let [u, v, w] = self.vel;
        ([x, y, z, self.density], [u, v, w, f32::from_bits(self.id)])
    }

    /// A particle from its two elements of the split sorted copy. That copy holds no
    /// acceleration (forces computes it) and no pressure (its readers take the equation of
    /// state of the density): both are 0 here.
    pub fn from_sorted(pos: [f32; 4], vel: [f32; 4]) -> Self {
        Self {
            pos: [pos[0], pos[1], pos[2]],
            id: vel[3].to_bits(),
            vel: [vel[0], vel[1], vel[2]],
            density: pos[3],
            acc: [0.0; 3],
            pressure: 0.0,
        }
    }
}

/// The reduced guards and measures (WGSL `Diag`), in f32.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuDiagnostics {
    /// Kinetic energy \[J\].
    pub kinetic: f32,
    /// Potential energy in gravity \[J\].
    pub potential: f32,
    /// Elastic energy of the compression \[J\].
    pub internal: f32,
    /// Σ m |v| \[kg·m/s\], the scale momentum errors are measured against.
    pub momentum_scale: f32,
    /// Linear momentum Σ m v \[kg·m/s\].
    pub momentum: [f32; 3],
    /// Fastest speed \[m/s\].
    pub v_max: f32,
    /// Angular momentum Σ m x × v about the origin \[kg·m²/s\].
    pub angular: [f32; 3],
    /// Smallest density \[kg/m³\].
    pub density_min: f32,
    /// Largest density \[kg/m³\].
    pub density_max: f32,
    /// Sum of the densities \[kg/m³\] (its mean over `finite`).
    pub density_sum: f32,
    /// Particles outside the box.
    pub outside_box: u32,
    /// Particles within 0.1 Δx of a wall.
    pub on_wall: u32,
    /// Particles with a NaN or infinite value.
    pub non_finite: u32,
    /// Particles whose cell, before the clamp to the border cells, lies outside the grid.
    pub out_of_grid: u32,
    /// Particles with finite values (those the sums are over).
    pub finite: u32,
    /// Particles whose id is not below the particle count.
    pub bad_id: u32,
}

/// Uniform of one scan level and of the diagnostics' final fold (WGSL `ScanParams`, `DiagParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLen {
    /// Items the pass covers.
    pub len: u32,
    /// Padding to the uniform's 16 bytes.
    pub _pad: [u32; 3],
}

impl GpuLen {
    /// The uniform of a length.
    pub fn new(len: u32) -> Self {
        Self { len, _pad: [0; 3] }
    }
}

/// Most mesh obstacles a GPU scene may have: their poses share one uniform block
/// ([`GpuBoundaryParams`], WGSL `MAX_BODIES`).
pub const MAX_GPU_BODIES: usize = 16;

/// One boundary particle of a mesh obstacle as the GPU stores it (WGSL `BoundaryParticle`),
/// 80 bytes: the fields of `sph_core::reference::Boundary` at one index, so the sort moves
/// them together.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuBoundaryParticle {
    /// Position \[m\].
    pub pos: [f32; 3],
    /// Ψ_b \[kg\].
    pub psi: f32,
    /// Velocity \[m/s\] (zero for a static body).
    pub vel: [f32; 3],
    /// The static part of its density \[kg/m³\].
    pub static_density: f32,
    /// Position at t = 0 \[m\] (what a moving body's particle is placed from).
    pub rest: [f32; 3],
    /// Density at the last evaluation \[kg/m³\].
    pub density: f32,
    /// The fluid's pressure force on it at the last evaluation \[N\].
    pub pressure_force: [f32; 3],
    /// Pressure at the last evaluation \[Pa\].
    pub pressure: f32,
    /// The fluid's friction force on it at the last evaluation \[N\].
    pub friction_force: [f32; 3],
    /// The obstacle it samples (its index in the scene).
    pub body: u32,
}

/// One obstacle in the boundary's uniform block (WGSL `Body`): its pose x ↦ R x + T at the
/// step's time in f32 (from `Motion::pose(t)` in f64), its velocity field
/// v(x) = `linear` + `omega` × (x − `center`), its rest bounds and its triangles.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuBody {
    /// Rows of R (w unused).
    pub rotation: [[f32; 4]; 3],
    /// T \[m\] (w unused).
    pub translation: [f32; 4],
    /// The velocity's translation part \[m/s\] (w: 1 for a moving body, else 0).
    pub linear: [f32; 4],
    /// The rotation rate \[rad/s\] (w unused).
    pub omega: [f32; 4],
    /// A point on the rotation's axis \[m\] (w unused).
    pub center: [f32; 4],
    /// Lower corner of the mesh at t = 0 \[m\] (w: 1 when the fluid is inside, a container).
    pub lo: [f32; 4],
    /// Upper corner of the mesh at t = 0 \[m\] (w: the length of its diagonal).
    pub hi: [f32; 4],
    /// First triangle, triangle count, unused, unused.
    pub triangles: [u32; 4],
}

/// The boundary stages' uniform block (WGSL `BoundaryParams`): counts and the bodies at one
/// step's time.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuBoundaryParams {
    /// Boundary particles.
    pub count: u32,
    /// Obstacles.
    pub bodies: u32,
    /// Time of the poses \[s\] (informative).
    pub time: f32,
    /// Ψ_b's scale m Σ_plane \[kg\] (for a recomputation of the volumes).
    pub volume_scale: f32,
    /// Every obstacle; the first `bodies` are used.
    pub body: [GpuBody; MAX_GPU_BODIES],
}

/// One triangle of an obstacle's mesh at t = 0 for the GPU keep-out (WGSL `Triangle`): its
/// corners, and the angle-weighted pseudo-normals (Bærentzen & Aanæs 2005) of its face, its
/// edges (ab, bc, ca) and its corners, for the inside test of the closest point's feature.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangle {
    /// Corners a, b, c (w unused).
    pub corner: [[f32; 4]; 3],
    /// The face's outward normal (w unused).
    pub face: [f32; 4],
    /// Pseudo-normals of edges ab, bc, ca (w unused).
    pub edge: [[f32; 4]; 3],
    /// Pseudo-normals of corners a, b, c (w unused).
    pub vertex: [[f32; 4]; 3],
}
