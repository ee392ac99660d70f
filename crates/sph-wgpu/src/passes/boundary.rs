//! The boundary stages of mesh obstacles, the registry of their pipelines and bind groups
//! beside the fluid's (`super`'s registry, which a scene without obstacles runs alone,
//! exactly as before). Each stage is one module (`boundary_density`, …) beside its shader and
//! its CPU twin in `sph_core::reference::boundary`; [`BoundaryStage`] lists them in step order.
//! Moving bodies' particles are sorted by the fluid's own hash, scan and scatter stages, bound
//! to a second set of the fluid's buffers sized for the boundary particles.

use super::boundary_density::BoundaryDensity;
use super::boundary_forces::BoundaryForces;
use super::boundary_gather::{BoundaryCells, BoundaryGather};
use super::boundary_particle_density::BoundaryParticleDensity;
use super::boundary_place::BoundaryPlace;
use super::boundary_reaction::BoundaryReaction;
use super::boundary_volume::BoundaryVolume;
use super::keep_out::KeepOut;
use super::{entry_pipeline, Bind, GpuStage, SinglePass, StagePipelines};
use super::{hash::Hash, scan::Scan, scatter::Scatter};
use crate::error::GpuError;
use crate::pipelines::shader_module;
use crate::scan::entry;
use crate::simulation::{BoundaryBuffers, Buffers, Dispatches};

/// One boundary stage: its shader's name and entry point, its bindings and its dispatch.
pub(crate) trait BoundaryDispatch {
    /// The shader's file name (and, unless [`Self::ENTRY`] says otherwise, its entry point's).
    const NAME: &'static str;
    /// The entry point.
    const ENTRY: &'static str = Self::NAME;
    /// Whether it reads the boundary's uniform block (binding 7, one slot per substep).
    const POSED: bool = false;
    /// The (binding, buffer) pairs of its bind group, but the uniform block.
    fn bindings<'a>(f: &'a Buffers, b: &'a BoundaryBuffers) -> Vec<(u32, &'a wgpu::Buffer)>;
    /// Its workgroups.
    fn groups(fluid: &Dispatches, b: &BoundaryBuffers) -> [u32; 3];
}

/// The boundary stages of a step, in the order they run (the sort of a moving body's
/// particles is part of `Place`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BoundaryStage {
    /// Moving bodies placed at the substep's pose, sorted and gathered (`boundary_place.wgsl`,
    /// the fluid's sort stages, `boundary_gather.wgsl`), and where a moving body shares the
    /// scene with another their Ψ_b recomputed (`boundary_volume.wgsl`); after integrate.
    Place,
    /// Particles the drift carried into a body put back out (`keep_out.wgsl`); after Place.
    KeepOut,
    /// The boundary's share of the fluid's density (`boundary_density.wgsl`); after density.
    Density,
    /// The boundary particles' densities (`boundary_particle_density.wgsl`).
    ParticleDensity,
    /// The boundary's accelerations on the fluid (`boundary_forces.wgsl`); after forces.
    Forces,
    /// The fluid's force on each boundary particle (`boundary_reaction.wgsl`).
    Reaction,
}

impl BoundaryStage {
    /// Lower-case name (as in timings and labels).
    pub fn name(self) -> &'static str {
        match self {
            Self::Place => BoundaryPlace::NAME,
            Self::KeepOut => KeepOut::NAME,
            Self::Density => BoundaryDensity::NAME,
            Self::ParticleDensity => BoundaryParticleDensity::NAME,
            Self::Forces => BoundaryForces::NAME,
            Self::Reaction => BoundaryReaction::NAME,
        }
    }
}

/// The compiled boundary pipelines (made with the fluid's, once per device).
#[derive(Clone, Debug)]
pub(crate) struct BoundaryPipelines {
    place: wgpu::ComputePipeline,
    gather: wgpu::ComputePipeline,
    cells: wgpu::ComputePipeline,
    volume: wgpu::ComputePipeline,
    keep_out: wgpu::ComputePipeline,
    density: wgpu::ComputePipeline,
    particle_density: wgpu::ComputePipeline,
    forces: wgpu::ComputePipeline,
    reaction: wgpu::ComputePipeline,
}

fn compile<S: BoundaryDispatch>(device: &wgpu::Device) -> wgpu::ComputePipeline {
    entry_pipeline(device, &shader_module(device, S::NAME), S::ENTRY)
}

impl BoundaryPipelines {
    pub fn compile(device: &wgpu::Device) -> Self {
        Self {
            place: compile::<BoundaryPlace>(device),
            gather: compile::<BoundaryGather>(device),
            cells: compile::<BoundaryCells>(device),
            volume: compile::<BoundaryVolume>(device),
            keep_out: compile::<KeepOut>(device),
            density: compile::<BoundaryDensity>(device),
            particle_density: compile::<BoundaryParticleDensity>(device),
            forces: compile::<BoundaryForces>(device),
            reaction: compile::<BoundaryReaction>(device),
        }
    }
}

/// The fluid's sort stages bound to the boundary's proxies.
struct ProxySort {
    hash: Hash,
    scan: Scan,
    scatter: Scatter,
}

/// Every boundary stage bound to one scene; the posed ones once per uniform slot.
pub(crate) struct BoundaryBindings {
    place: Vec<SinglePass>,
    sort: Option<ProxySort>,
    gather: SinglePass,
    cells: SinglePass,
    /// Ψ_b recomputed after each placement (only where a moving body has company).
    volume: Option<SinglePass>,
    keep_out: Vec<SinglePass>,
    density: SinglePass,
    particle_density: SinglePass,
    forces: SinglePass,
    reaction: SinglePass,
}

/// What the boundary stages bind: the device, the fluid's buffers and sizes, the boundary's.
pub(crate) struct BoundaryBind<'a> {
    pub device: &'a wgpu::Device,
    pub fluid: &'a Buffers,
    pub sizes: &'a Dispatches,
    pub boundary: &'a BoundaryBuffers,
}

impl BoundaryBind<'_> {
    fn one<S: BoundaryDispatch>(&self, pipeline: &wgpu::ComputePipeline, slot: u32) -> SinglePass {
        let buffers = S::bindings(self.fluid, self.boundary);
        let mut entries: Vec<_> = buffers.iter().map(|&(i, buf)| entry(i, buf)).collect();
        if S::POSED {
            let b = self.boundary;
            entries.push(wgpu::BindGroupEntry {
                binding: 7,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &b.poses,
                    offset: slot as u64 * b.stride,
                    size: wgpu::BufferSize::new(
                        std::mem::size_of::<crate::layout::GpuBoundaryParams>() as u64,
                    ),
                }),
            });
        }
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&format!("sph.bind.{}.{slot}", S::ENTRY)),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        SinglePass {
            bind,
            groups: S::groups(self.sizes, self.boundary),
        }
    }

    fn slots<S: BoundaryDispatch>(&self, pipeline: &wgpu::ComputePipeline) -> Vec<SinglePass> {
        (0..self.boundary.slots)
            .map(|k| self.one::<S>(pipeline, k))
            .collect()
    }
}

impl BoundaryBindings {
    /// Binds every boundary stage (and, for moving bodies, the fluid's sort stages over the
    /// proxies).
    pub fn bind(
        s: &BoundaryBind<'_>,
        p: &BoundaryPipelines,
        fluid: &StagePipelines,
    ) -> Result<Self, GpuError> {
        let sort = match &s.boundary.sort {
            Some(buffers) => {
                let scene = Bind {
                    device: s.device,
                    buffers,
                    sizes: &s.boundary.sizes,
                };
                Some(ProxySort {
                    hash: Hash::bind(&scene, &fluid.hash)?,
                    scan: Scan::bind(&scene, &fluid.scan)?,
                    scatter: Scatter::bind(&scene, &fluid.scatter)?,
                })
            }
            None => None,
        };
        Ok(Self {
            place: s.slots::<BoundaryPlace>(&p.place),
            sort,
            gather: s.one::<BoundaryGather>(&p.gather, 0),
            cells: s.one::<BoundaryCells>(&p.cells, 0),
            volume: s
                .boundary
                .volumes_move
                .then(|| s.one::<BoundaryVolume>(&p.volume, 0)),
            keep_out: s.slots::<KeepOut>(&p.keep_out),
            density: s.one::<BoundaryDensity>(&p.density, 0),
            particle_density: s.one::<BoundaryParticleDensity>(&p.particle_density, 0),
            forces: s.one::<BoundaryForces>(&p.forces, 0),
            reaction: s.one::<BoundaryReaction>(&p.reaction, 0),
        })
    }

    /// Rebinds the posed stages after the uniform block grew.
    pub fn rebind_slots(&mut self, s: &BoundaryBind<'_>, p: &BoundaryPipelines) {
        self.place = s.slots::<BoundaryPlace>(&p.place);
        self.keep_out = s.slots::<KeepOut>(&p.keep_out);
        if self.volume.is_some() {
            self.volume = Some(s.one::<BoundaryVolume>(&p.volume, 0));
        }
    }

    /// Records one stage into an open compute pass; posed stages read uniform slot `slot`.
    /// Place records nothing for a static scene.
    pub fn record(
        &self,
        p: &BoundaryPipelines,
        fluid: &StagePipelines,
        stage: BoundaryStage,
        slot: u32,
        pass: &mut wgpu::ComputePass<'_>,
    ) {
        let slot = slot as usize;
        match stage {
            BoundaryStage::Place => {
                let Some(sort) = &self.sort else { return };
                self.place[slot].record(&p.place, pass);
                sort.hash.record(&fluid.hash, pass);
                sort.scan.record(&fluid.scan, pass);
                sort.scatter.record(&fluid.scatter, pass);
                self.gather.record(&p.gather, pass);
                self.cells.record(&p.cells, pass);
                if let Some(volume) = &self.volume {
                    volume.record(&p.volume, pass);
                }
            }
            BoundaryStage::KeepOut => self.keep_out[slot].record(&p.keep_out, pass),
            BoundaryStage::Density => self.density.record(&p.density, pass),
            BoundaryStage::ParticleDensity => {
                self.particle_density.record(&p.particle_density, pass)
            }
            BoundaryStage::Forces => self.forces.record(&p.forces, pass),
            BoundaryStage::Reaction => self.reaction.record(&p.reaction, pass),
        }
    }
}
