//! The physics cases of VALIDATION.md on the GPU solver (sph-wgpu), judged by the same
//! yardsticks as the CPU reference (`sph_suite::validation`): a column at rest holding
//! hydrostatic pressure, and the dam break of Martin & Moyce (1952) at a = 20 Δx. The guards
//! come from the GPU's own diagnostics reduction. On lavapipe they take about a minute together.

use sph_core::scene::Scene;
use sph_core::Formulation;
use sph_suite::validation::column::{self, Hydrostatics, HEIGHT};
use sph_suite::validation::{
    column_height, compare_front, surge_front, MARTIN_MOYCE_FRONT, MARTIN_MOYCE_HEIGHT,
};
use sph_wgpu::{context, GpuContext, Pipelines, Simulation};

fn gpu() -> GpuContext {
    let ctx = context::create_headless()
        .unwrap_or_else(|e| panic!("the GPU physics tests need an adapter: {e}"));
    context::panic_on_uncaptured_errors(&ctx.device);
    println!("adapter: {}", context::describe(&ctx.info));
    ctx
}

fn advance(ctx: &GpuContext, sim: &mut Simulation, steps: u32) {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    sim.step(&mut enc, steps);
    ctx.queue.submit([enc.finish()]);
}

#[test]
fn gpu_resting_column_holds_hydrostatic_pressure() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let scene = column::scene(Formulation::Consistent);
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    let g = 9.81f32;
    let settle = column::settle_time();
    let mut ke_peak = 0.0f64;
    while sim.time() < settle {
        advance(&ctx, &mut sim, 100);
        let d = sim.diagnostics(&ctx.device, &ctx.queue).unwrap();
        d.check_guards(&scene.params, HEIGHT).unwrap();
        ke_peak = ke_peak.max(d.kinetic_energy);
    }
    let d = sim.diagnostics(&ctx.device, &ctx.queue).unwrap();
    let snap = sim.read_particles(&ctx.device, &ctx.queue).unwrap();
    let m = Hydrostatics::measure(&snap, &scene.params);
    let surface = m.surface;
    println!(
        "after {:.2} s ({} steps): KE {:.3e} (peak {ke_peak:.3e}), v_max {:.4}, on wall {}; {m:?}",
        sim.time(),
        sim.steps(),
        d.kinetic_energy,
        d.v_max,
        d.on_wall
    );
    assert_eq!(d.outside_box, 0);
    assert!(
        d.kinetic_energy <= 0.05 * ke_peak,
        "KE {} > 5% of its peak {ke_peak}",
        d.kinetic_energy
    );
    let v_lim = 0.05 * (g * HEIGHT).sqrt();
    assert!(d.v_max <= v_lim, "v_max {} > {v_lim}", d.v_max);
    assert!(
        (surface / HEIGHT - 1.0).abs() <= 0.05,
        "surface at {surface}, started at {HEIGHT}"
    );
    assert!(
        (d.on_wall as f64) < 0.05 * sim.len() as f64,
        "{} particles on a wall",
        d.on_wall
    );

    assert!(
        m.slope_error().abs() <= 0.05,
        "pressure slope {} vs ρ̄g {}",
        m.pressure_slope,
        m.rho_g
    );
    let c = scene.params.sound_speed();
    let tol = g * HEIGHT / (c * c) + 0.01;
    assert!(
        m.interior_density_error <= tol,
        "interior density off by {}",
        m.interior_density_error
    );
}

#[test]
fn gpu_dam_break_front_matches_martin_moyce() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    // The built-in scene is VALIDATION.md's: a = 0.1 m = 20 Δx, quasi-2D, 4,800 particles.
    let scene = Scene::builtin("dam_break").unwrap();
    let a = 0.1f64;
    let dx = scene.params.spacing;
    assert!((a as f32 / dx - 20.0).abs() < 1e-3);
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    let g = scene.params.gravity.length() as f64;
    let t_scale = (2.0 * g / a).sqrt(); // T = n t √(g/a), n = √2
    let every = ((0.05 / t_scale) / sim.derived().dt as f64)
        .round()
        .max(1.0) as u32;
    let (mut front, mut height) = (vec![], vec![]);
    loop {
        let snap = sim.read_particles(&ctx.device, &ctx.queue).unwrap();
        let t = sim.time() * t_scale;
        let z = surge_front(&snap.pos, &snap.neighbours, scene.params.box_min.x) as f64 / a;
        front.push((t, z));
        let y = column_height(&snap.pos, &snap.neighbours, 0.0, 0.0, 2.0 * dx) + 0.5 * dx;
        height.push((t / 2f64.sqrt(), y as f64 / (2.0 * a)));
        let d = sim.diagnostics(&ctx.device, &ctx.queue).unwrap();
        d.check_guards(&scene.params, 0.2).unwrap();
        if t > 3.35 {
            break;
        }
        advance(&ctx, &mut sim, every);
    }
    for (t, z) in front.iter().step_by(6) {
        println!("T {t:.2} Z {z:.3}");
    }
    let r = compare_front(&front, &MARTIN_MOYCE_FRONT, 0.8, 3.0);
    println!(
        "GPU front vs Martin & Moyce after {} steps: {r:?}",
        sim.steps()
    );
    assert!(r.points >= 12, "{r:?}");
    assert!(r.max_error <= 0.15 && r.mean_error <= 0.08, "{r:?}");
    assert!(r.slope <= 2.0, "front faster than Ritter's ideal: {r:?}");
    let r = compare_front(&height, &MARTIN_MOYCE_HEIGHT, 0.5, 2.3);
    println!("GPU residual column vs Martin & Moyce: {r:?}");
    assert!(
        r.points >= 9 && r.mean_error <= 0.08 && r.max_error <= 0.15,
        "{r:?}"
    );
}
