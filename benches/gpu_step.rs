//! One step of the GPU solver (sph-wgpu) on the dam break, at 16k and 64k particles, on the
//! adapter `sph_wgpu::create_headless` picks (WGPU_ADAPTER_NAME / WGPU_BACKEND, else the best
//! GPU, else lavapipe). Each iteration records, submits and waits for one step.
//!
//! `cargo bench --bench gpu_step`; criterion's throughput is particle·steps/s. Per-pass GPU
//! times (timestamp queries): `sph bench --backend gpu`. Numbers: benches/README.md.

use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use sph_core::scene::Scene;
use sph_wgpu::{create_headless, wgpu, Pipelines, Simulation};
use std::time::Duration;

fn gpu_step(c: &mut Criterion) {
    let gpu =
        create_headless().expect("a wgpu adapter (lavapipe: apt-get install mesa-vulkan-drivers)");
    let pipelines = Pipelines::new(&gpu.device).expect("a device within the pipelines' limits");
    let mut group = c.benchmark_group(format!("gpu_step/dam_break/{}", gpu.info.name));
    group
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(10));
    let step = |sim: &mut Simulation| {
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        sim.step(&mut enc, 1);
        gpu.queue.submit([enc.finish()]);
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("the GPU finishes the step");
    };
    for n in [16_384usize, 65_536] {
        let scene = Scene::builtin("dam_break")
            .expect("a built-in scene")
            .with_particles(n);
        let mut sim =
            Simulation::new(&gpu.device, &pipelines, &scene).expect("the built-in scene fits");
        // The first dispatches compile the shaders on some drivers.
        for _ in 0..5 {
            step(&mut sim);
        }
        group.throughput(Throughput::Elements(sim.len() as u64));
        group.bench_function(BenchmarkId::from_parameter(sim.len()), |b| {
            b.iter(|| step(&mut sim))
        });
    }
    group.finish();
}

criterion_group!(benches, gpu_step);
criterion_main!(benches);
