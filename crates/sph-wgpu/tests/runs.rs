//! Whole runs on the GPU against the CPU reference, reproducibility, the diagnostics
//! reduction, timestamps, and the errors for missing adapters and too-large scenes.

mod common;

use common::{gpu, run};
use glam::Vec3A;
use sph_core::diagnostics::Diagnostics;
use sph_core::reference::CpuSolver;
use sph_core::scene::Scene;
use sph_core::Formulation;
use sph_wgpu::{
    context, ContextOptions, GpuContext, GpuError, ParticleBuffer, Pipelines, Simulation,
};

fn steps(ctx: &GpuContext, sim: &mut Simulation, n: u32) {
    run(ctx, |enc| sim.step(enc, n));
}

/// Largest position difference by particle id [m], and the largest relative density difference.
fn compare(
    gpu: &sph_core::reference::ParticleSnapshot,
    cpu: &sph_core::reference::ParticleSnapshot,
) -> (f32, f32) {
    let dx = gpu
        .pos
        .iter()
        .zip(&cpu.pos)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f32::max);
    let drho = gpu
        .density
        .iter()
        .zip(&cpu.density)
        .map(|(a, b)| (a - b).abs() / b)
        .fold(0.0, f32::max);
    (dx, drho)
}

#[test]
fn gpu_and_cpu_runs_agree_particle_by_particle() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    // The quasi-2D dam break in both formulations, and a ball falling into a pool in a cube
    // (walls, edges and corners on every axis, an initial velocity).
    for (name, formulation) in [
        ("dam_break", Formulation::Consistent),
        ("dam_break", Formulation::Classic),
        ("drop", Formulation::Consistent),
    ] {
        let mut scene = Scene::builtin(name).unwrap().with_particles(2000);
        scene.params.formulation = formulation;
        if formulation == Formulation::Classic {
            scene.params.viscosity = 0.2;
        }
        let mut cpu = CpuSolver::new(&scene).unwrap();
        let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
        assert_eq!(sim.len(), cpu.len());
        assert_eq!(sim.derived(), cpu.derived());
        // The first evaluation and v^{-1/2}.
        let (dx, drho) = compare(
            &sim.read_particles(&ctx.device, &ctx.queue).unwrap(),
            &cpu.snapshot(),
        );
        assert!(
            dx == 0.0 && drho <= 1e-6,
            "{name} {formulation:?} at start: dx {dx} drho {drho}"
        );
        let h = scene.params.h;
        let mut moved = 0.0f32;
        // Bitwise equal on lavapipe's Vulkan; adapters that fuse or round differently drift
        // apart slowly (lavapipe's GL: 4e-5 h and 1.2e-4 in density after 250 steps).
        for block in 0..5 {
            steps(&ctx, &mut sim, 50);
            cpu.run(50);
            let (g, c) = (
                sim.read_particles(&ctx.device, &ctx.queue).unwrap(),
                cpu.snapshot(),
            );
            let (dx, drho) = compare(&g, &c);
            eprintln!(
                "{name} {formulation:?}, step {}: max |Δx| {dx:e} m ({:e} h), max |Δρ|/ρ {drho:e}",
                50 * (block + 1),
                dx / h
            );
            assert!(
                dx <= 1e-3 * h,
                "{name} {formulation:?}, step {}: positions differ by {dx} m",
                50 * (block + 1)
            );
            assert!(
                drho <= 1e-3,
                "{name} {formulation:?}: densities differ by {drho}"
            );
            // A pair at almost exactly h counts on one side of the cut-off or the other as
            // the adapter rounds r² (bitwise equal on lavapipe's Vulkan, not on its GL).
            let off: Vec<(u32, u32)> = g
                .neighbours
                .iter()
                .zip(&c.neighbours)
                .filter(|(a, b)| a != b)
                .map(|(a, b)| (*a, *b))
                .collect();
            assert!(
                off.len() <= g.neighbours.len() / 100
                    && off.iter().all(|(a, b)| a.abs_diff(*b) <= 2),
                "{name} {formulation:?}: neighbour counts differ: {off:?}"
            );
            let v = g
                .vel
                .iter()
                .zip(&c.vel)
                .map(|(a, b)| (*a - *b).length())
                .fold(0.0, f32::max);
            let v_max = c.vel.iter().map(|v| v.length()).fold(0.0, f32::max);
            assert!(
                v <= 1e-2 * v_max,
                "{name} {formulation:?}: velocities differ by {v} m/s (fastest {v_max} m/s)"
            );
            moved = g
                .pos
                .iter()
                .zip(&scene.particles().unwrap())
                .map(|(p, q)| (*p - q.pos).length())
                .fold(0.0, f32::max);
        }
        // The comparison is only worth something if the fluid moved.
        assert!(
            moved > 0.2 * h,
            "{name} {formulation:?}: fastest particle moved only {moved} m"
        );
        // Storage (sorted) order agrees too: same sort, same ids in each slot.
        let raw = sim
            .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
            .unwrap();
        let ids: Vec<u32> = raw.iter().map(|q| q.id).collect();
        assert_eq!(ids, cpu.raw().id, "{name} {formulation:?}: sorted order");
    }
}

#[test]
fn the_same_input_gives_bitwise_the_same_output() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let scene = Scene::builtin("drop").unwrap().with_particles(3000);
    let runs: Vec<Vec<sph_wgpu::GpuParticle>> = (0..2)
        .map(|_| {
            let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
            for _ in 0..3 {
                steps(&ctx, &mut sim, 40);
            }
            sim.read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
                .unwrap()
        })
        .collect();
    assert!(bytemuck::cast_slice::<_, u8>(&runs[0]) == bytemuck::cast_slice::<_, u8>(&runs[1]));
    // One step of 120 substeps records the same as 3 × 40.
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    steps(&ctx, &mut sim, 120);
    let one = sim
        .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
        .unwrap();
    assert!(bytemuck::cast_slice::<_, u8>(&one) == bytemuck::cast_slice::<_, u8>(&runs[0]));
}

#[test]
fn gpu_diagnostics_match_the_cpu_measures() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    // 5000 particles: several workgroups and a partial last one.
    let scene = Scene::builtin("drop").unwrap().with_particles(5000);
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    steps(&ctx, &mut sim, 30);
    let g = sim.diagnostics(&ctx.device, &ctx.queue).unwrap();
    let raw = sim
        .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
        .unwrap();
    let half = 0.5 * sim.derived().dt;
    let pos: Vec<Vec3A> = raw.iter().map(|q| Vec3A::from(q.pos)).collect();
    let vel: Vec<Vec3A> = raw
        .iter()
        .map(|q| Vec3A::from(q.vel) + Vec3A::from(q.acc) * half)
        .collect();
    let rho: Vec<f32> = raw.iter().map(|q| q.density).collect();
    let c = Diagnostics::compute(sim.params(), sim.derived().mass, &pos, &vel, &rho);
    assert_eq!(
        (g.particles, g.outside_box, g.on_wall, g.non_finite),
        (c.particles, c.outside_box, c.on_wall, c.non_finite)
    );
    let rel = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs().max(1e-12);
    assert!(
        rel(g.kinetic_energy, c.kinetic_energy, 1e-4),
        "{} {}",
        g.kinetic_energy,
        c.kinetic_energy
    );
    assert!(rel(g.potential_energy, c.potential_energy, 1e-4));
    assert!(
        (g.internal_energy - c.internal_energy).abs()
            <= 1e-3 * c.internal_energy.abs() + 1e-6 * c.potential_energy.abs(),
        "internal {} {} potential {}",
        g.internal_energy,
        c.internal_energy,
        c.potential_energy
    );
    assert!((g.momentum - c.momentum).length() <= 1e-4 * c.momentum_scale);
    assert!(rel(g.momentum_scale, c.momentum_scale, 1e-4));
    assert!(
        (g.angular_momentum - c.angular_momentum).length()
            <= 1e-4 * c.angular_momentum.length().max(1e-9)
    );
    assert_eq!(
        (g.v_max, g.density_min, g.density_max),
        (c.v_max, c.density_min, c.density_max)
    );
    assert!(rel(g.density_mean as f64, c.density_mean as f64, 1e-5));
    assert!(c.kinetic_energy > 0.0);
    g.check_guards(sim.params(), scene.fluid_height()).unwrap();
    let raw_g = sim.gpu_diagnostics(&ctx.device, &ctx.queue).unwrap();
    assert_eq!(
        (raw_g.out_of_grid, raw_g.bad_id, raw_g.finite),
        (0, 0, sim.len() as u32)
    );

    // A NaN is counted, not hidden, and kept out of the sums.
    let mut bad = raw.clone();
    bad[7].pos[1] = f32::NAN;
    bad[9].vel[0] = f32::INFINITY;
    bad[11].pos[0] = -1.0;
    bad[13].id = 1 << 30;
    bad[15].pos[2] = sim.params().box_max.z;
    sim.write_raw(&ctx.queue, &bad);
    let g = sim.gpu_diagnostics(&ctx.device, &ctx.queue).unwrap();
    assert_eq!((g.non_finite, g.out_of_grid, g.bad_id), (2, 2, 1), "{g:?}");
    let pos: Vec<Vec3A> = bad.iter().map(|q| Vec3A::from(q.pos)).collect();
    let vel: Vec<Vec3A> = bad
        .iter()
        .map(|q| Vec3A::from(q.vel) + Vec3A::from(q.acc) * half)
        .collect();
    let c = Diagnostics::compute(sim.params(), sim.derived().mass, &pos, &vel, &rho);
    assert_eq!(
        (g.outside_box, g.on_wall),
        (c.outside_box as u32, c.on_wall as u32)
    );
    assert_eq!((g.outside_box, g.on_wall), (1, 2));
    assert!(g.kinetic.is_finite() && g.finite as usize == sim.len() - 2);
}

#[test]
fn timestamps_give_every_stage_a_time() {
    let ctx = gpu();
    if !ctx
        .device
        .features()
        .contains(wgpu::Features::TIMESTAMP_QUERY)
    {
        panic!(
            "adapter {} has no TIMESTAMP_QUERY; lavapipe has it",
            ctx.info.name
        );
    }
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let scene = Scene::builtin("dam_break").unwrap().with_particles(2000);
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    assert!(sim.read_pass_times(&ctx.device).unwrap().is_none());
    assert!(sim.enable_timestamps(&ctx.device, &ctx.queue, 4));
    steps(&ctx, &mut sim, 6);
    let t = sim.read_pass_times(&ctx.device).unwrap().unwrap();
    assert_eq!(t.steps, 4, "only 4 substeps fit the query set");
    let names: Vec<&str> = t.per_step_ms.iter().map(|(n, _)| *n).collect();
    assert_eq!(
        names,
        [
            "integrate",
            "hash",
            "scan",
            "scatter",
            "reorder",
            "ranges",
            "density",
            "forces"
        ]
    );
    assert!(t
        .per_step_ms
        .iter()
        .all(|(_, ms)| *ms >= 0.0 && ms.is_finite()));
    let density = t.per_step_ms[6].1;
    assert!(density > 0.0 && t.total_ms() > density, "{t:?}");
    // Timing changes nothing in the results.
    let mut plain = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    steps(&ctx, &mut plain, 6);
    assert_eq!(
        plain
            .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
            .unwrap(),
        sim.read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
            .unwrap()
    );
}

#[test]
fn missing_adapters_are_errors_that_say_what_to_install() {
    let e = context::create_headless_with(&ContextOptions {
        backends: Some(wgpu::Backends::empty()),
        adapter_name: None,
    })
    .unwrap_err();
    assert!(matches!(e, GpuError::NoAdapter { .. }), "{e:?}");
    assert!(e.to_string().contains("mesa-vulkan-drivers"), "{e}");

    let e = context::create_headless_with(&ContextOptions {
        backends: None,
        adapter_name: Some("no such adapter 42".into()),
    })
    .unwrap_err();
    let GpuError::AdapterNotFound { seen, .. } = &e else {
        panic!("{e:?}")
    };
    assert!(!seen.is_empty(), "{e}");
    assert!(context::list_adapters(None)
        .iter()
        .any(|a| seen.contains(&a.name)));
}

/// A device with the adapter's limits but some made small, to reach the checks cheaply.
fn small_device(
    ctx: &GpuContext,
    f: impl FnOnce(&mut wgpu::Limits),
) -> (wgpu::Device, wgpu::Queue) {
    let mut limits = ctx.adapter.limits();
    f(&mut limits);
    let (d, q) = pollster::block_on(ctx.adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("test.small_device"),
        required_limits: limits,
        ..Default::default()
    }))
    .unwrap();
    context::panic_on_uncaptured_errors(&d);
    (d, q)
}

#[test]
fn sizes_past_the_limits_are_refused_or_split() {
    let ctx = gpu();
    let scene = Scene::builtin("dam_break").unwrap().with_particles(30_000);
    let (device, _) = small_device(&ctx, |l| l.max_storage_buffer_binding_size = 1 << 20);
    let e = Simulation::new(&device, &Pipelines::new(&device).unwrap(), &scene).unwrap_err();
    assert!(
        matches!(
            e,
            GpuError::TooLarge {
                limit_name: "max_storage_buffer_binding_size",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("particles"), "{e}");

    // 16 workgroups per dimension: 2000 particles take 8 groups, the grid's cells 17+ groups,
    // so the cell passes and the scan are split over y. Results must not change.
    let scene = Scene::builtin("dam_break").unwrap().with_particles(2000);
    let (device, queue) = small_device(&ctx, |l| l.max_compute_workgroups_per_dimension = 16);
    let pipelines = Pipelines::new(&device).unwrap();
    let mut split = Simulation::new(&device, &pipelines, &scene).unwrap();
    assert!(split.num_cells() > 16 * 256, "{} cells", split.num_cells());
    let mut enc = device.create_command_encoder(&Default::default());
    split.step(&mut enc, 20);
    queue.submit([enc.finish()]);
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut whole = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    steps(&ctx, &mut whole, 20);
    assert_eq!(
        split
            .read_raw(&device, &queue, ParticleBuffer::State)
            .unwrap(),
        whole
            .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
            .unwrap()
    );
    // Past 16² groups nothing can split: 70 000 particles need 274.
    let big = Scene::builtin("dam_break").unwrap().with_particles(70_000);
    let e = Simulation::new(&device, &Pipelines::new(&device).unwrap(), &big).unwrap_err();
    assert!(
        e.to_string()
            .contains("max_compute_workgroups_per_dimension"),
        "{e}"
    );
}
