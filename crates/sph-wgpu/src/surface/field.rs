//! Stage 3, the field (`shaders/surface_field.wgsl`; CPU twin
//! [`sph_core::surface::brick_field`]): each particle adds the metaball falloff to the points
//! of the active bricks within R, as u32 fixed point through atomics, one invocation per
//! particle and z-plane of its reach. Integer sums do not depend on the order of the
//! additions, so the field, and the whole mesh, is bitwise the same on every run (a splat of
//! f32 atomics would not be). A gather was tried too (each particle listed with the bricks it
//! reaches, one workgroup per brick summing its 512 points over the list, tiled through
//! workgroup memory, no atomics on the field): the same sums, but on lavapipe 1.9× slower at
//! 64k particles and cell 0.5 (705 against 346 ms for the field), 1.2× at cell 0.25, from
//! testing ~850 listed particles per point where ~65 reach it. Splitting the splat by (y, z)
//! rows instead of by z-planes gave the same sums and was slower everywhere it was measured:
//! 15–18% on lavapipe (dam break's initial block, cell 0.5: 1637 against 1423 ms for the field
//! at 64k particles), 4–11% on the H100 at 1M in one submission (17.7 against 17.0 ms at
//! t = 0, 23.3 against 20.9 at t = 0.4; benches/README.md), so it was removed. The scale is the power of two
//! that leaves room for [`FIELD_HEADROOM`] times the fluid's plateau; a sum past 2³² sets the
//! status buffer's overflow word ([`super::GpuSurfaceError::FieldOverflow`]), never wraps.
//!
//! It runs in the same compute pass as the cell stage, every window's splat before any
//! classification (a window's corners and gradients reach into its neighbours').
//!
//! With the anisotropic kernel ([`super::anisotropy`]) the splat is `splat_ellipsoids` of
//! the particles' ellipsoids; then every window's keep pass (`shaders/surface_keep.wgsl`)
//! reads that field at the particles and writes the balls that lift the points left below
//! γ · iso, and a second `splat_ellipsoids` adds them.

use super::anisotropy::Ellipsoids;
use super::buffers::{bind, compile, groups, part, whole, Grown};
use super::windows::BoundWindow;
use crate::error::GpuError;
use crate::pipelines::dispatch;
pub use sph_core::surface::{fixed_point_scale, FIELD_HEADROOM};

/// The compiled splats and the keep pass.
#[derive(Clone, Debug)]
pub(super) struct FieldPipelines {
    splat: wgpu::ComputePipeline,
    splat_ellipsoids: wgpu::ComputePipeline,
    keep: wgpu::ComputePipeline,
}

impl FieldPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [splat, splat_ellipsoids] =
            compile(device, "surface_field", ["splat", "splat_ellipsoids"]);
        let [keep] = compile(device, "surface_keep", ["keep_particles"]);
        Self {
            splat,
            splat_ellipsoids,
            keep,
        }
    }
}

/// What each particle splats.
#[derive(Clone, Copy)]
pub(super) enum Splat<'a> {
    /// The isotropic kernel's sphere at each position of this particle buffer.
    Spheres(&'a wgpu::Buffer),
    /// The anisotropic kernel's ellipsoids, then the keep step's balls.
    Ellipsoids(&'a Ellipsoids),
}

/// The anisotropic kernel's bindings of a frame: the ellipsoids' splat, the keep pass and the
/// keep balls' splat, per window.
struct KeepStep {
    keeps: Vec<wgpu::BindGroup>,
    keep_splats: Vec<wgpu::BindGroup>,
    keep: wgpu::Buffer,
    keep_bytes: u64,
    particle_groups: [u32; 3],
}

/// Invocations of the splat per particle: the points within R of a coordinate along one axis
/// are at most floor(2R/cell) + 1; one more against rounding (an idle invocation costs
/// nothing).
pub(super) fn splat_planes(radius: f32, cell: f32) -> u32 {
    (2.0 * radius as f64 / cell as f64).floor() as u32 + 2
}

/// The workgroups of the splat of `count` particles, `splat_planes` invocations each.
pub(super) fn splat_groups(
    device: &wgpu::Device,
    count: u32,
    splat_planes: u32,
) -> Result<[u32; 3], GpuError> {
    groups(device, "splat", count as u64 * splat_planes as u64)
}

/// The field buffer: one fixed-point u32 per point of the active bricks, slot by slot.
pub(super) struct Field {
    values: Grown,
}

/// The splat of one frame, bound per window.
pub(super) struct FieldPass {
    pub(super) values: wgpu::Buffer,
    bytes: u64,
    splats: Vec<wgpu::BindGroup>,
    groups: [u32; 3],
    keep: Option<KeepStep>,
}

impl Field {
    pub(super) fn new() -> Self {
        Self {
            values: Grown::windowed("sph.surface.field"),
        }
    }

    /// The field of `point_bytes`, bound in `windows`, with the splat's other inputs.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        p: &FieldPipelines,
        windows: &[BoundWindow],
        point_bytes: u64,
        source: Splat<'_>,
        brick_map: &wgpu::Buffer,
        status: &wgpu::Buffer,
        groups: [u32; 3],
    ) -> Result<FieldPass, GpuError> {
        let values = self.values.get_owned(device, point_bytes)?;
        let splat_with = |w: &BoundWindow, pipeline, input: &wgpu::Buffer| {
            bind(
                device,
                pipeline,
                "sph.surface.splat",
                &[
                    whole(0, &w.uniform),
                    match source {
                        Splat::Spheres(..) => whole(1, input),
                        Splat::Ellipsoids(_) => whole(5, input),
                    },
                    whole(2, brick_map),
                    whole(4, status),
                    part(3, &values, w.range),
                ],
            )
        };
        let (splats, keep) = match source {
            Splat::Spheres(particles) => {
                let splats = windows
                    .iter()
                    .map(|w| splat_with(w, &p.splat, particles))
                    .collect();
                (splats, None)
            }
            Splat::Ellipsoids(e) => {
                let splats = windows
                    .iter()
                    .map(|w| splat_with(w, &p.splat_ellipsoids, &e.ellipsoids))
                    .collect();
                let keeps = windows
                    .iter()
                    .map(|w| {
                        bind(
                            device,
                            &p.keep,
                            "sph.surface.keep",
                            &[
                                whole(0, &w.uniform),
                                whole(1, brick_map),
                                part(3, &values, w.range),
                                whole(5, &e.ellipsoids),
                                whole(6, &e.keep),
                                whole(7, &e.uniform),
                            ],
                        )
                    })
                    .collect();
                let keep_splats = windows
                    .iter()
                    .map(|w| splat_with(w, &p.splat_ellipsoids, &e.keep))
                    .collect();
                let keep = KeepStep {
                    keeps,
                    keep_splats,
                    keep: e.keep.clone(),
                    keep_bytes: 64 * e.count as u64,
                    particle_groups: super::buffers::groups(device, "keep", e.count as u64)?,
                };
                (splats, Some(keep))
            }
        };
        Ok(FieldPass {
            values,
            bytes: point_bytes,
            splats,
            groups,
            keep,
        })
    }

    /// The field of the last run, if there was one.
    pub(super) fn last(&self) -> Option<&wgpu::Buffer> {
        self.values.current()
    }
}

impl FieldPass {
    /// Zeroes the sums and the keep balls (before the pass).
    pub(super) fn clear(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.values, 0, Some(self.bytes));
        if let Some(k) = &self.keep {
            enc.clear_buffer(&k.keep, 0, Some(k.keep_bytes));
        }
    }

    pub(super) fn record(&self, p: &FieldPipelines, pass: &mut wgpu::ComputePass<'_>) {
        let Some(k) = &self.keep else {
            for bg in &self.splats {
                dispatch(pass, &p.splat, bg, self.groups);
            }
            return;
        };
        // Every window's ellipsoids before any keep pass reads the field, and every keep
        // pass before its balls are added.
        for bg in &self.splats {
            dispatch(pass, &p.splat_ellipsoids, bg, self.groups);
        }
        for bg in &k.keeps {
            dispatch(pass, &p.keep, bg, k.particle_groups);
        }
        for bg in &k.keep_splats {
            dispatch(pass, &p.splat_ellipsoids, bg, self.groups);
        }
    }
}
