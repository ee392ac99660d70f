//! The obstacles' boundary particles on the GPU: what the host makes once (the particles from
//! the CPU reference's [`Boundary::new`], sorted over the fluid's grid with Ψ_b and the static
//! density; each body's triangles with their pseudo-normals for the keep-out), the buffers the
//! boundary stages share, and the per-step poses of moving bodies (`Motion::pose(t)` in f64,
//! handed to the GPU as f32 matrices, one uniform slot per substep of a recorded step).

use super::{Buffers, Dispatches, SortedLayout};
use crate::error::GpuError;
use crate::layout::{
    GpuBody, GpuBoundaryParams, GpuBoundaryParticle, GpuParams, GpuTriangle, MAX_GPU_BODIES,
};
use sph_core::geometry::{Motion, TriMesh};
use sph_core::glam::{DVec3, Vec3};
use sph_core::reference::{boundary::plane_sum, Boundary, Constants};
use sph_core::scene::{FluidSide, InitialParticle, SceneGeometry};
use std::collections::HashMap;
use wgpu::util::DeviceExt;

/// The buffers of the boundary stages, by the names the shaders bind them under.
pub(crate) struct BoundaryBuffers {
    /// The boundary particles in cell order (`boundary`).
    pub particles: wgpu::Buffer,
    /// The placed particles before their sort (`next`; moving bodies only, else 1 particle).
    pub next: wgpu::Buffer,
    /// Each bucket's (start, end) over the boundary particles (`boundary_cells`).
    pub cells: wgpu::Buffer,
    /// Per fluid slot, 1 where a boundary particle was within h at the last density (`near`).
    pub near: wgpu::Buffer,
    /// Every body's triangles (`triangles`).
    pub triangles: wgpu::Buffer,
    /// Particles keep_out moved since the start (`kept`).
    pub kept: wgpu::Buffer,
    /// The boundary's uniform block, one slot per substep (`bparams`).
    pub poses: wgpu::Buffer,
    /// The proxies the fluid's sort stages sort the boundary particles by (moving bodies only):
    /// a second set of the fluid's buffers, for the boundary particles' count.
    pub sort: Option<Buffers>,
    /// The dispatch sizes of a pass over the boundary particles (and over the cells).
    pub sizes: Dispatches,
    /// Bytes of one uniform slot (a multiple of the device's uniform offset alignment).
    pub stride: u64,
    /// Slots in `poses`.
    pub slots: u32,
    /// Whether Ψ_b is recomputed after each placement (a moving body and another one).
    pub volumes_move: bool,
}

/// The host's side of the boundary: what the poses are made from, and the counts.
pub(crate) struct BoundaryHost {
    /// Each body's pose-independent part (bounds, side, triangles).
    pub bodies: Vec<GpuBody>,
    /// Each body's motion (`None`: static).
    pub motions: Vec<Option<Motion>>,
    /// Boundary particles per body.
    pub counts: Vec<usize>,
    /// Ψ_b's scale m Σ_plane.
    pub volume_scale: f32,
}

impl BoundaryHost {
    /// Whether a body moves.
    pub fn is_moving(&self) -> bool {
        self.motions.iter().any(Option::is_some)
    }

    /// The uniform block at time `t`.
    pub fn params_at(&self, count: u32, t: f64) -> GpuBoundaryParams {
        let mut out = GpuBoundaryParams {
            count,
            bodies: self.bodies.len() as u32,
            time: t as f32,
            volume_scale: self.volume_scale,
            body: [GpuBody::default(); MAX_GPU_BODIES],
        };
        for (k, (body, motion)) in self.bodies.iter().zip(&self.motions).enumerate() {
            out.body[k] = pose_at(*body, motion.as_ref(), t);
        }
        out
    }
}

/// `body` with its pose and velocity field at `t`, from the motion in f64.
fn pose_at(mut body: GpuBody, motion: Option<&Motion>, t: f64) -> GpuBody {
    let Some(m) = motion else {
        body.rotation = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ];
        return body;
    };
    let pose = m.pose(t);
    let r = pose.rotation;
    for (row, out) in body.rotation.iter_mut().enumerate() {
        *out = [
            r.x_axis[row] as f32,
            r.y_axis[row] as f32,
            r.z_axis[row] as f32,
            0.0,
        ];
    }
    body.translation = four(pose.translation.as_vec3(), 0.0);
    // v(x) = linear + ω × (x − center), the field Motion::velocity evaluates.
    let (linear, omega, center) = match *m {
        Motion::Velocity { velocity } => (velocity, Vec3::ZERO, Vec3::ZERO),
        Motion::Rotation { axis, center, rate } => {
            let omega = axis.as_dvec3().normalize() * (rate as f64).to_radians();
            (Vec3::ZERO, omega.as_vec3(), center)
        }
        Motion::Sine {
            axis,
            amplitude,
            period,
        } => {
            let w = std::f64::consts::TAU / period as f64;
            let v: DVec3 = axis.as_dvec3().normalize() * (amplitude as f64 * w * (w * t).cos());
            (v.as_vec3(), Vec3::ZERO, Vec3::ZERO)
        }
    };
    body.linear = four(linear, 1.0);
    body.omega = four(omega, 0.0);
    body.center = four(center, 0.0);
    body
}

fn four(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

/// The boundary particles of `boundary` as the GPU stores them.
pub(crate) fn gpu_particles(boundary: &Boundary) -> Vec<GpuBoundaryParticle> {
    (0..boundary.len())
        .map(|k| GpuBoundaryParticle {
            pos: boundary.pos[k].to_array(),
            psi: boundary.psi[k],
            vel: boundary.vel[k].to_array(),
            static_density: boundary.static_density[k],
            rest: boundary.rest[k].to_array(),
            density: boundary.density[k],
            pressure_force: boundary.pressure_force[k].to_array(),
            pressure: boundary.pressure[k],
            friction_force: boundary.friction_force[k].to_array(),
            body: boundary.body[k],
        })
        .collect()
}

/// Each bucket's (start, end) of a cell index, packed.
pub(crate) fn packed_cells(start: &[u32], end: &[u32]) -> Vec<[u32; 2]> {
    start.iter().zip(end).map(|(&s, &e)| [s, e]).collect()
}

/// The triangles of `mesh` with the pseudo-normals of their faces, edges (the sum of the two
/// faces' normals) and corners (the faces' normals weighted by the corner's angle).
pub(crate) fn gpu_triangles(mesh: &TriMesh) -> Vec<GpuTriangle> {
    let v = &mesh.vertices;
    let face: Vec<Vec3> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            (b - a).cross(c - a).normalize_or_zero()
        })
        .collect();
    let mut edges: HashMap<(u32, u32), Vec3> = HashMap::new();
    let mut corners = vec![Vec3::ZERO; v.len()];
    for (t, n) in mesh.triangles.iter().zip(&face) {
        for k in 0..3 {
            let (i, j, l) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            *edges.entry((i.min(j), i.max(j))).or_default() += *n;
            let (p, a, b) = (v[i as usize], v[j as usize], v[l as usize]);
            corners[i as usize] += *n * (a - p).angle_between(b - p);
        }
    }
    mesh.triangles
        .iter()
        .zip(&face)
        .map(|(t, n)| {
            let edge = |k: usize| {
                let (i, j) = (t[k], t[(k + 1) % 3]);
                four(edges[&(i.min(j), i.max(j))].normalize_or_zero(), 0.0)
            };
            GpuTriangle {
                corner: t.map(|i| four(v[i as usize], 0.0)),
                face: four(*n, 0.0),
                edge: [edge(0), edge(1), edge(2)],
                vertex: t.map(|i| four(corners[i as usize].normalize_or_zero(), 0.0)),
            }
        })
        .collect()
}

/// The host's side and the triangles of a scene's obstacles.
pub(crate) fn host_of(
    c: &Constants,
    spacing: f32,
    geometry: &SceneGeometry,
    boundary: &Boundary,
    scene: &str,
) -> Result<(BoundaryHost, Vec<GpuTriangle>), GpuError> {
    if geometry.obstacles.len() > MAX_GPU_BODIES {
        return Err(GpuError::ObstaclesUnsupported {
            scene: scene.to_owned(),
            count: geometry.obstacles.len(),
            why: format!("at most {MAX_GPU_BODIES} obstacles fit the GPU's boundary block"),
        });
    }
    let mut triangles = Vec::new();
    let mut bodies = Vec::new();
    for (m, side) in &geometry.obstacles {
        let (lo, hi) = m.query.bounds();
        let first = triangles.len() as u32;
        triangles.extend(gpu_triangles(&m.mesh));
        bodies.push(GpuBody {
            lo: four(lo, (*side == FluidSide::Inside) as u32 as f32),
            hi: four(hi, (hi - lo).length()),
            triangles: [first, m.mesh.triangles.len() as u32, 0, 0],
            ..GpuBody::default()
        });
    }
    let host = BoundaryHost {
        bodies,
        motions: geometry.obstacles.iter().map(|(m, _)| m.motion).collect(),
        counts: boundary.counts(),
        volume_scale: c.mass * plane_sum(c, spacing),
    };
    Ok((host, triangles))
}

impl BoundaryBuffers {
    /// The buffers of `boundary` (sorted over the fluid's grid by the host, as the CPU
    /// reference sorts it), for `n` fluid particles, with `slots` uniform slots.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        fluid: &GpuParams,
        boundary: &Boundary,
        host: &BoundaryHost,
        triangles: &[GpuTriangle],
        fluid_sizes: &Dispatches,
        grid: &sph_core::grid::Grid,
    ) -> Result<Self, GpuError> {
        use wgpu::BufferUsages as U;
        let len = boundary.len() as u32;
        let limits = device.limits();
        let sizes = Dispatches::check(&limits, grid, len.max(1))?;
        super::limits::check_binding(
            &limits,
            &format!("{len} boundary particles"),
            len as u64 * std::mem::size_of::<GpuBoundaryParticle>() as u64,
        )?;
        let init = |label: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let storage = U::STORAGE | U::COPY_SRC | U::COPY_DST;
        let particles = gpu_particles(boundary);
        let cells = packed_cells(&boundary.index.cell_start, &boundary.index.cell_end);
        let moving = host.is_moving();
        let next_len = if moving { particles.len() } else { 1 };
        let align = limits.min_uniform_buffer_offset_alignment as u64;
        let stride = (std::mem::size_of::<GpuBoundaryParams>() as u64).div_ceil(align) * align;
        let sort = moving.then(|| {
            let mut params = *fluid;
            params.num_particles = len;
            let proxies: Vec<InitialParticle> = boundary
                .pos
                .iter()
                .map(|&p| InitialParticle {
                    pos: p.into(),
                    vel: Vec3::ZERO,
                })
                .collect();
            Buffers::new(
                device,
                &params,
                &proxies,
                fluid_sizes.num_cells,
                SortedLayout::Split,
            )
        });
        // Slot 0 at t = 0, padded to the stride every slot takes.
        let mut first = bytemuck::bytes_of(&host.params_at(len, 0.0)).to_vec();
        first.resize(stride as usize, 0);
        Ok(Self {
            particles: init(
                "sph.boundary.particles",
                bytemuck::cast_slice(&particles),
                storage,
            ),
            next: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.boundary.next"),
                size: (next_len.max(1) * std::mem::size_of::<GpuBoundaryParticle>()) as u64,
                usage: storage,
                mapped_at_creation: false,
            }),
            cells: init("sph.boundary.cells", bytemuck::cast_slice(&cells), storage),
            near: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sph.boundary.near"),
                size: 4 * fluid_sizes.len.max(1) as u64,
                usage: storage,
                mapped_at_creation: false,
            }),
            triangles: init(
                "sph.boundary.triangles",
                bytemuck::cast_slice(triangles),
                storage,
            ),
            kept: init("sph.boundary.kept", &[0; 4], storage),
            poses: init("sph.boundary.params", &first, U::UNIFORM | U::COPY_DST),
            sort,
            sizes: Dispatches { len, ..sizes },
            stride,
            slots: 1,
            volumes_move: moving && host.bodies.len() > 1,
        })
    }

    /// Bytes of every boundary buffer.
    pub fn bytes(&self) -> u64 {
        [
            &self.particles,
            &self.next,
            &self.cells,
            &self.near,
            &self.triangles,
            &self.kept,
            &self.poses,
        ]
        .iter()
        .map(|b| b.size())
        .sum::<u64>()
            + self.sort.as_ref().map_or(0, Buffers::bytes)
    }

    /// Makes room for `slots` uniform slots (the old contents are dropped: every slot is
    /// written before the step that reads it).
    pub fn grow_slots(&mut self, device: &wgpu::Device, slots: u32) {
        self.poses = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph.boundary.params"),
            size: self.stride * slots as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.slots = slots;
    }
}

/// A scene's obstacles on the GPU: the buffers, the bound stages and the host's side.
pub(crate) struct GpuBoundary {
    /// Kept to grow the uniform slots and write the poses of moving bodies.
    pub device: wgpu::Device,
    pub buffers: BoundaryBuffers,
    pub bindings: crate::passes::BoundaryBindings,
    pub host: BoundaryHost,
}

impl GpuBoundary {
    /// Records the copy of the poses of substeps `1..=substeps` after step `steps` (time
    /// (steps + j) Δt for slot j − 1), growing the slots first where needed. Nothing for a
    /// static scene, whose one slot was written at the start.
    pub fn write_poses(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        fluid: (&Buffers, &Dispatches),
        pipelines: &crate::Pipelines,
        steps: u64,
        substeps: u32,
        dt: f32,
    ) {
        if !self.host.is_moving() || substeps == 0 {
            return;
        }
        if substeps > self.buffers.slots {
            self.buffers.grow_slots(&self.device, substeps);
            let bind = crate::passes::BoundaryBind {
                device: &self.device,
                fluid: fluid.0,
                sizes: fluid.1,
                boundary: &self.buffers,
            };
            self.bindings.rebind_slots(&bind, &pipelines.boundary);
        }
        let stride = self.buffers.stride as usize;
        let mut bytes = vec![0u8; stride * substeps as usize];
        for j in 0..substeps as usize {
            let t = (steps + j as u64 + 1) as f64 * dt as f64;
            let block = self.host.params_at(self.buffers.sizes.len, t);
            bytes[j * stride..j * stride + std::mem::size_of::<GpuBoundaryParams>()]
                .copy_from_slice(bytemuck::bytes_of(&block));
        }
        let staging = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sph.boundary.poses_upload"),
                contents: &bytes,
                usage: wgpu::BufferUsages::COPY_SRC,
            });
        encoder.copy_buffer_to_buffer(&staging, 0, &self.buffers.poses, 0, bytes.len() as u64);
    }
}

use super::Simulation;
use crate::readback::read_buffer;
use sph_core::reference::BodyForce;

impl Simulation {
    /// Whether the scene has mesh obstacles (and the step their boundary stages).
    pub fn has_obstacles(&self) -> bool {
        self.boundary.is_some()
    }

    /// Boundary particles of each mesh obstacle, in the scene's order (empty without).
    pub fn boundary_counts(&self) -> Vec<usize> {
        self.boundary
            .as_ref()
            .map_or_else(Vec::new, |b| b.host.counts.clone())
    }

    /// The boundary particles in their storage (cell) order at the last evaluation, as
    /// `sph_core::reference::Boundary` holds them (empty without obstacles).
    pub fn read_boundary(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Vec<GpuBoundaryParticle>, GpuError> {
        let Some(b) = &self.boundary else {
            return Ok(Vec::new());
        };
        self.prime_now(device, queue);
        let n = b.buffers.sizes.len as usize;
        read_buffer(
            device,
            queue,
            &b.buffers.particles,
            0,
            n,
            "boundary particles",
        )
    }

    /// Each bucket's (start, end) over the boundary particles (empty without obstacles).
    pub fn read_boundary_cells(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Vec<[u32; 2]>, GpuError> {
        let Some(b) = &self.boundary else {
            return Ok(Vec::new());
        };
        let n = self.sizes.num_cells as usize;
        read_buffer(device, queue, &b.buffers.cells, 0, n, "boundary cells")
    }

    /// Per fluid slot (storage order), 1 where a boundary particle was within h at the last
    /// density evaluation (empty without obstacles).
    pub fn read_near_boundary(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Vec<u32>, GpuError> {
        let Some(b) = &self.boundary else {
            return Ok(Vec::new());
        };
        self.prime_now(device, queue);
        let n = self.sizes.len as usize;
        read_buffer(device, queue, &b.buffers.near, 0, n, "boundary flags")
    }

    /// The force of the fluid on each obstacle (pressure and friction) at the last
    /// evaluation, in the scene's order: the boundary particles' forces read back and summed
    /// per body in f64 in storage order, as `CpuSolver::obstacle_forces` sums them. Empty
    /// without obstacles. Reads 80 bytes a boundary particle: call it when the forces are
    /// wanted (once a frame), not every step.
    pub fn obstacle_forces(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<Vec<BodyForce>, GpuError> {
        let Some(b) = &self.boundary else {
            return Ok(Vec::new());
        };
        let mut out = vec![BodyForce::default(); b.host.bodies.len()];
        for q in self.read_boundary(device, queue)? {
            let o = &mut out[q.body as usize];
            o.pressure += Vec3::from(q.pressure_force).as_dvec3();
            o.friction += Vec3::from(q.friction_force).as_dvec3();
        }
        Ok(out)
    }

    /// How many times a step carried a particle into an obstacle (or out of a container) and
    /// the keep-out put it back, since the start (0 without obstacles).
    pub fn kept_out(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<u64, GpuError> {
        let Some(b) = &self.boundary else {
            return Ok(0);
        };
        let k: Vec<u32> = read_buffer(device, queue, &b.buffers.kept, 0, 1, "keep-out count")?;
        Ok(k[0] as u64)
    }

    /// Overwrites the boundary particles (storage order, exactly as many as there are), e.g.
    /// with a CPU twin's output between two GPU stages.
    pub fn write_boundary(&self, queue: &wgpu::Queue, particles: &[GpuBoundaryParticle]) {
        if let Some(b) = &self.boundary {
            assert_eq!(particles.len(), b.buffers.sizes.len as usize);
            queue.write_buffer(&b.buffers.particles, 0, bytemuck::cast_slice(particles));
        }
    }
}
