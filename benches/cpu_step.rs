//! One step of the CPU reference solver on the dam break, at 16k and 64k particles.
//!
//! `cargo bench --bench cpu_step`; criterion's throughput is particle·steps/s.
//! Numbers and the machine they came from: benches/README.md.

use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use sph_core::reference::CpuSolver;
use sph_core::scene::Scene;
use std::time::Duration;

fn cpu_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("cpu_step/dam_break");
    group
        .sampling_mode(SamplingMode::Flat) // tens of ms per step: few, long iterations
        .sample_size(10)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(10));
    for n in [16_384usize, 65_536] {
        let scene = Scene::builtin("dam_break")
            .expect("a built-in scene")
            .with_particles(n);
        let mut solver = CpuSolver::new(&scene).expect("the built-in scene is valid");
        solver.run(5);
        group.throughput(Throughput::Elements(solver.len() as u64));
        group.bench_function(BenchmarkId::from_parameter(solver.len()), |b| {
            b.iter(|| solver.step())
        });
    }
    group.finish();
}

criterion_group!(benches, cpu_step);
criterion_main!(benches);
