//! The stages of a step, each one module beside its shader `shaders/<stage>.wgsl` and its CPU
//! twin `sph_core::reference::<stage>`: the module compiles its pipelines, binds its buffers,
//! picks its dispatch size and records its dispatches. The registry at the bottom is the one
//! list of the stages, in step order; [`Stage`], the pipelines of [`crate::Pipelines`] and the
//! bind groups of a [`crate::Simulation`] are generated from it. Adding a stage is its shader,
//! its module here, its CPU twin and one registry line.

mod boundary;
mod boundary_density;
mod boundary_forces;
mod boundary_gather;
mod boundary_particle_density;
mod boundary_place;
mod boundary_reaction;
mod boundary_volume;
mod density;
mod diagnostics;
mod forces;
mod hash;
mod integrate;
mod keep_out;
mod positions;
mod ranges;
mod reorder;
mod scan;
mod scatter;

pub use boundary::BoundaryStage;
pub(crate) use boundary::{BoundaryBind, BoundaryBindings, BoundaryPipelines};
pub(crate) use diagnostics::Diagnostics;
pub(crate) use positions::Positions;

use crate::error::GpuError;
use crate::pipelines::{compute_pipeline, dispatch, shader_module};
use crate::scan::entry;
use crate::simulation::{Buffers, Dispatches};

/// What a stage binds for one scene: the device, the scene's buffers and dispatch sizes.
pub(crate) struct Bind<'a> {
    pub device: &'a wgpu::Device,
    pub buffers: &'a Buffers,
    pub sizes: &'a Dispatches,
}

impl Bind<'_> {
    /// A bind group of `pipeline`'s group 0 (its layout derived from the shader), labelled
    /// `sph.bind.{label}`, from (binding, buffer) pairs.
    pub fn group(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        buffers: &[(u32, &wgpu::Buffer)],
    ) -> wgpu::BindGroup {
        let entries: Vec<_> = buffers.iter().map(|&(i, buf)| entry(i, buf)).collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&format!("sph.bind.{label}")),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    }

    /// A stage of one entry point, one bind group and one dispatch of `groups`.
    pub fn single(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        buffers: &[(u32, &wgpu::Buffer)],
        groups: [u32; 3],
    ) -> SinglePass {
        SinglePass {
            bind: self.group(label, pipeline, buffers),
            groups,
        }
    }
}

/// The pipeline of entry point `entry` of shader `shader` (`sph.pipeline.{entry}`).
pub(crate) fn entry_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    entry: &str,
) -> wgpu::ComputePipeline {
    compute_pipeline(device, module, "", entry)
}

/// The pipeline of a shader whose one entry point has the shader's name.
pub(crate) fn named_pipeline(device: &wgpu::Device, name: &str) -> wgpu::ComputePipeline {
    entry_pipeline(device, &shader_module(device, name), name)
}

/// The bound state of a stage of one dispatch.
pub(crate) struct SinglePass {
    bind: wgpu::BindGroup,
    groups: [u32; 3],
}

impl SinglePass {
    pub fn record(&self, pipeline: &wgpu::ComputePipeline, pass: &mut wgpu::ComputePass<'_>) {
        dispatch(pass, pipeline, &self.bind, self.groups);
    }
}

/// A stage of one entry point named as its shader, one bind group and one dispatch: its module
/// gives only its name, its bindings and what it runs over; [`Single`] does the rest.
pub(crate) trait SingleDispatch {
    /// The shader's file name and its entry point's.
    const NAME: &'static str;
    /// The (binding, buffer) pairs of its bind group.
    fn bindings(b: &Buffers) -> Vec<(u32, &wgpu::Buffer)>;
    /// Its workgroups.
    fn groups(sizes: &Dispatches) -> [u32; 3];
}

/// The bindings of a search over the sorted particles' neighbours writing to `output`: the
/// parameters, the sorted positions and densities, the cells' first slots that
/// `shared/neighbours.wgsl` binds at 2 (a bucket ends where the next starts), and the output
/// at 4 (density's neighbour counts, forces' state buffer). Forces adds the velocities at 3.
pub(crate) fn neighbour_search<'a>(
    b: &'a Buffers,
    output: &'a wgpu::Buffer,
) -> Vec<(u32, &'a wgpu::Buffer)> {
    vec![
        (0, &b.params),
        (1, &b.sorted_pos),
        (2, &b.cell_start),
        (4, output),
    ]
}

/// The [`GpuStage`] of a [`SingleDispatch`].
pub(crate) struct Single<S>(SinglePass, std::marker::PhantomData<S>);

impl<S: SingleDispatch> GpuStage for Single<S> {
    type Pipelines = wgpu::ComputePipeline;

    fn compile(device: &wgpu::Device) -> wgpu::ComputePipeline {
        named_pipeline(device, S::NAME)
    }

    fn bind(s: &Bind<'_>, p: &wgpu::ComputePipeline) -> Result<Self, GpuError> {
        let bindings = S::bindings(s.buffers);
        let pass = s.single(S::NAME, p, &bindings, S::groups(s.sizes));
        Ok(Self(pass, std::marker::PhantomData))
    }

    fn record(&self, p: &wgpu::ComputePipeline, pass: &mut wgpu::ComputePass<'_>) {
        self.0.record(p, pass);
    }
}

/// A stage: its pipelines, compiled once per device, and its bind groups for one scene.
pub(crate) trait GpuStage: Sized {
    /// The compiled pipelines of the stage.
    type Pipelines: Clone + std::fmt::Debug;
    /// Compiles the stage's shader.
    fn compile(device: &wgpu::Device) -> Self::Pipelines;
    /// Binds the stage to one scene's buffers.
    fn bind(scene: &Bind<'_>, pipelines: &Self::Pipelines) -> Result<Self, GpuError>;
    /// Records the stage's dispatches into an open compute pass.
    fn record(&self, pipelines: &Self::Pipelines, pass: &mut wgpu::ComputePass<'_>);
}

/// Generates [`Stage`], [`StagePipelines`] and [`StageBindings`] from the registry's lines
/// `Variant name: Type`, each with its doc comment.
macro_rules! registry {
    ($($(#[$doc:meta])* $variant:ident $name:ident: $ty:ty,)*) => {
        /// One compute pass of a step.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Stage {
            $($(#[$doc])* $variant,)*
        }

        impl Stage {
            /// The stages of one step, in order.
            pub const STEP: [Stage; [$(stringify!($name)),*].len()] = [$(Stage::$variant),*];

            /// Lower-case name (as in timings, labels and the shader's file name).
            pub fn name(self) -> &'static str {
                match self {
                    $(Stage::$variant => stringify!($name),)*
                }
            }
        }

        /// The compiled pipelines of every stage.
        #[derive(Clone, Debug)]
        pub(crate) struct StagePipelines {
            $(pub $name: <$ty as GpuStage>::Pipelines,)*
        }

        impl StagePipelines {
            pub fn compile(device: &wgpu::Device) -> Self {
                Self { $($name: <$ty>::compile(device),)* }
            }
        }

        /// Every stage bound to one scene.
        pub(crate) struct StageBindings {
            $(pub $name: $ty,)*
        }

        impl StageBindings {
            pub fn bind(scene: &Bind<'_>, p: &StagePipelines) -> Result<Self, GpuError> {
                Ok(Self { $($name: <$ty>::bind(scene, &p.$name)?,)* })
            }

            /// Records one stage into an open compute pass.
            pub fn record(&self, p: &StagePipelines, stage: Stage, pass: &mut wgpu::ComputePass<'_>) {
                match stage {
                    $(Stage::$variant => self.$name.record(&p.$name, pass),)*
                }
            }
        }
    };
}

registry! {
    /// Leapfrog kick and drift, walls (`integrate.wgsl`).
    Integrate integrate: integrate::Integrate,
    /// Cell hash and per-cell counts (`hash.wgsl`).
    Hash hash: hash::Hash,
    /// Exclusive prefix sum of the counts: each cell's first slot (`scan.wgsl`).
    Scan scan: scan::Scan,
    /// Stable counting-sort scatter: the sorted order (`scatter.wgsl`).
    Scatter scatter: scatter::Scatter,
    /// Particles gathered into sorted order (`reorder.wgsl`).
    Reorder reorder: reorder::Reorder,
    /// Cell ends (`ranges.wgsl`).
    Ranges ranges: Single<ranges::Ranges>,
    /// Density, pressure, neighbour counts (`density.wgsl`).
    Density density: Single<density::Density>,
    /// Accelerations; writes the sorted particles back to the state buffer (`forces.wgsl`).
    Forces forces: Single<forces::Forces>,
}
