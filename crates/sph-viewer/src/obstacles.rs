//! A scene's mesh obstacles and containers on the GPU, drawn with the fluid
//! (`shaders/render_obstacles.wgsl`): every body's triangles uploaded once, in scene
//! coordinates at t = 0, and each frame only the bodies' poses at the frame's time (80 bytes a
//! body), so a moving paddle or stirrer costs no mesh upload per frame.
//!
//! A body the fluid lies outside of (an obstacle) is opaque by default; a container (the fluid
//! inside) is see-through, or it would hide the water it holds.

use bytemuck::{Pod, Zeroable};
use glam::{DMat4, Mat4, Vec4};
use sph_core::geometry::{Motion, TriMesh};
use sph_core::scene::{FluidSide, SceneGeometry};
use wgpu::util::DeviceExt;

/// One body's pose and colour, WGSL `Body` in `render_obstacles.wgsl` (its layout is checked by
/// `tests/shaders.rs`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct BodyDraw {
    /// Scene coordinates at t = 0 to scene coordinates at the frame's time.
    pub model: [[f32; 4]; 4],
    /// Linear RGB and opacity.
    pub color: [f32; 4],
}

/// How the bodies are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Opacity {
    /// Obstacles opaque, containers see-through.
    #[default]
    Auto,
    /// Every body see-through.
    SeeThrough,
    /// Every body opaque.
    Opaque,
}

/// The opacity of a see-through body.
pub const SEE_THROUGH_ALPHA: f32 = 0.3;

/// Warm grey, linear RGB: apart from the water's blues and the speed ramp.
const BODY_COLOR: [f32; 3] = [0.42, 0.38, 0.33];

/// A body to draw: its mesh at t = 0, how it moves, and which side the fluid is on.
#[derive(Clone, Copy, Debug)]
pub struct Body<'a> {
    pub mesh: &'a TriMesh,
    pub motion: Option<Motion>,
    pub side: FluidSide,
}

/// The bodies' triangles and poses on the device.
#[derive(Debug)]
pub struct ObstacleMeshes {
    pub(crate) positions: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) poses: wgpu::Buffer,
    /// Per body: its first corner in `indices`, its corner count, and whether it is opaque.
    pub(crate) ranges: Vec<(u32, u32, bool)>,
    motions: Vec<Option<Motion>>,
    colors: Vec<[f32; 4]>,
}

impl ObstacleMeshes {
    /// Uploads `bodies` (none: `None`, nothing to draw) with `opacity`.
    pub fn new(device: &wgpu::Device, bodies: &[Body<'_>], opacity: Opacity) -> Option<Self> {
        if bodies.is_empty() {
            return None;
        }
        let (mut positions, mut indices, mut ranges) = (vec![], vec![], vec![]);
        let mut colors = vec![];
        for b in bodies {
            let base = (positions.len() / 3) as u32;
            positions.extend(b.mesh.vertices.iter().flat_map(|v| v.to_array()));
            let first = indices.len() as u32;
            indices.extend(b.mesh.triangles.iter().flatten().map(|&i| base + i));
            let opaque = match opacity {
                Opacity::Auto => b.side == FluidSide::Outside,
                Opacity::SeeThrough => false,
                Opacity::Opaque => true,
            };
            ranges.push((first, indices.len() as u32 - first, opaque));
            let alpha = if opaque { 1.0 } else { SEE_THROUGH_ALPHA };
            colors.push([BODY_COLOR[0], BODY_COLOR[1], BODY_COLOR[2], alpha]);
        }
        let init = |label: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let motions: Vec<Option<Motion>> = bodies.iter().map(|b| b.motion).collect();
        let storage = wgpu::BufferUsages::STORAGE;
        Some(Self {
            positions: init(
                "sph.viewer.obstacles.positions",
                bytemuck::cast_slice(&positions),
                storage,
            ),
            indices: init(
                "sph.viewer.obstacles.indices",
                bytemuck::cast_slice(&indices),
                storage,
            ),
            poses: init(
                "sph.viewer.obstacles.poses",
                bytemuck::cast_slice(&draws(&motions, &colors, 0.0)),
                storage | wgpu::BufferUsages::COPY_DST,
            ),
            ranges,
            motions,
            colors,
        })
    }

    /// The obstacles and containers of a scene's geometry.
    pub fn of_geometry(
        device: &wgpu::Device,
        geometry: &SceneGeometry,
        opacity: Opacity,
    ) -> Option<Self> {
        let bodies: Vec<Body<'_>> = geometry
            .obstacles
            .iter()
            .map(|(p, side)| Body {
                mesh: &p.mesh,
                motion: p.motion,
                side: *side,
            })
            .collect();
        Self::new(device, &bodies, opacity)
    }

    /// Each body's pose and colour at time `t` \[s\] (the motions' poses, evaluated in f64).
    pub fn draws(&self, t: f64) -> Vec<BodyDraw> {
        draws(&self.motions, &self.colors, t)
    }

    /// Puts every body at its pose at time `t` \[s\] for the next frames drawn.
    pub fn set_time(&self, queue: &wgpu::Queue, t: f64) {
        if self.motions.iter().any(Option::is_some) {
            queue.write_buffer(&self.poses, 0, bytemuck::cast_slice(&self.draws(t)));
        }
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.ranges.len()
    }

    /// Whether there is none (never: [`ObstacleMeshes::new`] gives `None` then).
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }

    /// Triangles of all bodies.
    pub fn triangles(&self) -> u32 {
        self.ranges.iter().map(|r| r.1 / 3).sum()
    }

    /// The colour of body `k` (linear RGB and opacity).
    pub fn color(&self, k: usize) -> Vec4 {
        Vec4::from_array(self.colors[k])
    }
}

fn draws(motions: &[Option<Motion>], colors: &[[f32; 4]], t: f64) -> Vec<BodyDraw> {
    motions
        .iter()
        .zip(colors)
        .map(|(m, &color)| {
            let model = m.map_or(Mat4::IDENTITY, |m| {
                let p = m.pose(t);
                DMat4::from_mat3_translation(p.rotation, p.translation).as_mat4()
            });
            BodyDraw {
                model: model.to_cols_array_2d(),
                color,
            }
        })
        .collect()
}
