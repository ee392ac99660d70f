//! Stage 3, the field (`shaders/surface_field.wgsl`; CPU twin
//! [`sph_core::surface::brick_field`]): each particle adds the metaball falloff to the points
//! of the active bricks within R, as u32 fixed point through atomics, one invocation per
//! particle and z-plane of its reach. Integer sums do not depend on the order of the
//! additions, so the field, and the whole mesh, is bitwise the same on every run (a splat of
//! f32 atomics would not be). A gather was tried too (each particle listed with the bricks it
//! reaches, one workgroup per brick summing its 512 points over the list, tiled through
//! workgroup memory, no atomics on the field): the same sums, but on lavapipe 1.9× slower at
//! 64k particles and cell 0.5 (705 against 346 ms for the field), 1.2× at cell 0.25, from
//! testing ~850 listed particles per point where ~65 reach it. The scale is the power of two
//! that leaves room for [`FIELD_HEADROOM`] times the fluid's plateau; a sum past 2³² sets the
//! status buffer's overflow word ([`super::GpuSurfaceError::FieldOverflow`]), never wraps.
//!
//! It runs in the same compute pass as the cell stage, every window's splat before any
//! classification (a window's corners and gradients reach into its neighbours').

use super::buffers::{bind, compile, groups, part, whole, Grown};
use super::windows::BoundWindow;
use crate::error::GpuError;
use crate::pipelines::dispatch;
pub use sph_core::surface::{fixed_point_scale, FIELD_HEADROOM};

/// The compiled splat.
#[derive(Clone, Debug)]
pub(super) struct FieldPipelines {
    splat: wgpu::ComputePipeline,
}

impl FieldPipelines {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let [splat] = compile(device, "surface_field", ["splat"]);
        Self { splat }
    }
}

/// Invocations of the splat per particle: the points within R of a coordinate along one axis
/// are at most floor(2R/cell) + 1; one more against rounding (an idle invocation costs
/// nothing).
pub(super) fn splat_planes(radius: f32, cell: f32) -> u32 {
    (2.0 * radius as f64 / cell as f64).floor() as u32 + 2
}

/// The workgroups of the splat of `count` particles.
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
        particles: &wgpu::Buffer,
        brick_map: &wgpu::Buffer,
        status: &wgpu::Buffer,
        groups: [u32; 3],
    ) -> Result<FieldPass, GpuError> {
        let values = self.values.get_owned(device, point_bytes)?;
        let splats = windows
            .iter()
            .map(|w| {
                bind(
                    device,
                    &p.splat,
                    "sph.surface.splat",
                    &[
                        whole(0, &w.uniform),
                        whole(1, particles),
                        whole(2, brick_map),
                        whole(4, status),
                        part(3, &values, w.range),
                    ],
                )
            })
            .collect();
        Ok(FieldPass {
            values,
            bytes: point_bytes,
            splats,
            groups,
        })
    }

    /// The field of the last run, if there was one.
    pub(super) fn last(&self) -> Option<&wgpu::Buffer> {
        self.values.current()
    }
}

impl FieldPass {
    /// Zeroes the sums (before the pass).
    pub(super) fn clear(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.values, 0, Some(self.bytes));
    }

    pub(super) fn record(&self, p: &FieldPipelines, pass: &mut wgpu::ComputePass<'_>) {
        for bg in &self.splats {
            dispatch(pass, &p.splat, bg, self.groups);
        }
    }
}
