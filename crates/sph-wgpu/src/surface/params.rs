//! What every surface pass reads: the uniform block ([`GpuSurfaceParams`], WGSL
//! `SurfaceParams` of `shaders/shared/surface.wgsl`) and the marching cubes tables
//! ([`GpuTables`], WGSL `Tables` of `shaders/shared/surface_points.wgsl`). A layout test
//! (`tests/surface_layout.rs`) holds both to the shaders' sizes and offsets.

use super::windows::{MeshWindow, Window};
use bytemuck::{Pod, Zeroable};
use sph_core::surface::tables::{CORNERS, EDGE_KEYS, TRIANGLES};

/// The uniform block of every surface pass (WGSL `SurfaceParams`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSurfaceParams {
    /// Lower corner of the sampling grid \[m\].
    pub origin: [f32; 3],
    /// Edge of a sampling cell \[m\].
    pub cell: f32,
    /// Grid points per axis.
    pub dims: [u32; 3],
    /// Particles.
    pub num_particles: u32,
    /// Bricks per axis.
    pub bricks: [u32; 3],
    /// Words between two particles' positions.
    pub stride: u32,
    /// Particle radius of the metaball field \[m\].
    pub radius: f32,
    /// 1 / `cell`.
    pub inv_cell: f32,
    /// 1 / `radius`.
    pub inv_radius: f32,
    /// iso · plateau, in raw field units.
    pub iso: f32,
    /// Field to fixed-point scale.
    pub to_fixed: f32,
    /// 1 / `to_fixed`.
    pub from_fixed: f32,
    /// Active bricks.
    pub num_active: u32,
    /// Bricks in all.
    pub num_bricks: u32,
    /// Invocations of the splat per particle: the z-planes its reach can span.
    pub splat_planes: u32,
    /// The window's own slots (see [`Window`]).
    pub own_first: u32,
    /// How many.
    pub own_slots: u32,
    /// The slots its per-point bindings start at and hold.
    pub bound_first: u32,
    /// How many.
    pub bound_slots: u32,
    /// The brick z-layers of its own slots.
    pub own_bz_lo: u32,
    /// The last.
    pub own_bz_hi: u32,
    /// The first vertex and the first triangle of the mesh's bindings (see [`MeshWindow`]).
    pub vertex_offset: u32,
    /// The first triangle.
    pub triangle_offset: u32,
    /// The farthest a particle's metaball reaches from the particle \[m\]
    /// ([`SurfaceParams::reach`](sph_core::surface::SurfaceParams::reach) in metres): the
    /// bricks within it are active.
    pub reach: f32,
    /// Padding to a multiple of 16 bytes.
    pub _pad: [u32; 2],
}

impl GpuSurfaceParams {
    /// These parameters for the passes of one window.
    pub fn for_window(&self, w: &Window) -> Self {
        Self {
            own_first: w.own_first,
            own_slots: w.own_slots,
            bound_first: w.bound_first,
            bound_slots: w.bound_slots,
            own_bz_lo: w.own_bz[0],
            own_bz_hi: w.own_bz[1],
            ..*self
        }
    }

    /// These parameters for emission in mesh window `mw` of window `w`.
    pub fn for_mesh_window(&self, w: &Window, mw: &MeshWindow) -> Self {
        Self {
            own_first: mw.own_first,
            own_slots: mw.own_slots,
            vertex_offset: mw.vertex_offset,
            triangle_offset: mw.triangle_offset,
            ..self.for_window(w)
        }
    }
}

/// The marching cubes tables as the shaders read them (WGSL `Tables`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuTables {
    /// Per case: edge numbers 4 bits each, 15 after the last (x: slots 0–7, y: 8–15), and
    /// the triangle count (z).
    pub cases: [[u32; 4]; 256],
    /// Per edge: offset of its lower point (xyz) and axis (w).
    pub edges: [[u32; 4]; 12],
    /// Per corner: offset from the cell's lowest point.
    pub corners: [[u32; 4]; 8],
}

impl GpuTables {
    /// Packs [`TRIANGLES`], [`EDGE_KEYS`] and [`CORNERS`].
    pub fn new() -> Self {
        let mut t = Self::zeroed();
        for (case, row) in TRIANGLES.iter().enumerate() {
            let mut words = [0u32; 2];
            let mut count = 0u32;
            for (slot, &e) in row.iter().enumerate() {
                let nibble = if e < 0 { 15 } else { e as u32 };
                if e >= 0 {
                    count += 1;
                }
                words[slot / 8] |= nibble << (4 * (slot % 8));
            }
            t.cases[case] = [words[0], words[1], count / 3, 0];
        }
        for (e, (off, axis)) in EDGE_KEYS.iter().enumerate() {
            t.edges[e] = [off[0], off[1], off[2], *axis as u32];
        }
        for (k, c) in CORNERS.iter().enumerate() {
            t.corners[k] = [c[0], c[1], c[2], 0];
        }
        t
    }
}

impl Default for GpuTables {
    fn default() -> Self {
        Self::new()
    }
}
