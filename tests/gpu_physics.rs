//! The physics cases of VALIDATION.md on the GPU solver (sph-wgpu), judged by the same
//! yardsticks as the CPU reference (`sph_suite::validation`): a column at rest holding
//! hydrostatic pressure, and the dam break of Martin & Moyce (1952) at a = 20 Δx. The guards
//! come from the GPU's own diagnostics reduction. On lavapipe they take about a minute together.

use glam::Vec3;
use sph_core::scene::{Block, Scene};
use sph_core::{Formulation, SimParams};
use sph_suite::validation::{
    column_height, compare_front, linear_fit, surge_front, MARTIN_MOYCE_FRONT, MARTIN_MOYCE_HEIGHT,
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

const DX: f32 = 0.005;
const HEIGHT: f32 = 0.12;
const WIDTH: f32 = 0.06;

/// The column of `tests/rest_cpu.rs`: 12 × 24 × 6 particles in a box twice its height.
fn column() -> Scene {
    let g = Vec3::new(0.0, -9.81, 0.0);
    let depth = 6.0 * DX;
    Scene {
        name: "column".into(),
        description: String::new(),
        params: SimParams {
            spacing: DX,
            h: 2.0 * DX,
            stiffness: SimParams::stiffness_for_height(g, HEIGHT),
            viscosity: 0.05,
            gravity: g,
            box_max: Vec3::new(WIDTH, 2.0 * HEIGHT, depth),
            formulation: Formulation::Consistent,
            ..SimParams::default()
        },
        blocks: vec![Block {
            min: Vec3::ZERO,
            max: Vec3::new(WIDTH, HEIGHT, depth),
            velocity: Vec3::ZERO,
        }],
        spheres: vec![],
        jitter: sph_core::scene::DEFAULT_JITTER,
        seed: 7,
    }
}

#[test]
fn gpu_resting_column_holds_hydrostatic_pressure() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device);
    let scene = column();
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    let g = 9.81f32;
    let settle = (7.0 * (HEIGHT / g).sqrt()).max(1.0) as f64;
    let mut ke_peak = 0.0f64;
    while sim.time() < settle {
        advance(&ctx, &mut sim, 100);
        let d = sim.diagnostics(&ctx.device, &ctx.queue).unwrap();
        d.check_guards(&scene.params, HEIGHT).unwrap();
        ke_peak = ke_peak.max(d.kinetic_energy);
    }
    let d = sim.diagnostics(&ctx.device, &ctx.queue).unwrap();
    let snap = sim.read_particles(&ctx.device, &ctx.queue).unwrap();
    let surface = snap
        .pos
        .iter()
        .zip(&snap.neighbours)
        .filter(|(_, &n)| n >= 5)
        .map(|(p, _)| p.y)
        .fold(0.0, f32::max)
        + 0.5 * DX;
    println!(
        "after {:.2} s ({} steps): KE {:.3e} (peak {ke_peak:.3e}), v_max {:.4}, surface {surface:.4}, on wall {}",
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

    let (mut depth, mut p, mut rho) = (vec![], vec![], vec![]);
    for i in 0..sim.len() {
        let z = surface - snap.pos[i].y;
        if z > 0.2 * HEIGHT && z < 0.8 * HEIGHT {
            depth.push(z as f64);
            p.push(snap.pressure[i] as f64);
            rho.push(snap.density[i] as f64);
        }
    }
    let rho_bar = rho.iter().sum::<f64>() / rho.len() as f64;
    let (slope, _) = linear_fit(&depth, &p);
    let expect = rho_bar * g as f64;
    println!(
        "pressure slope {slope:.1} Pa/m, ρ̄g = {expect:.1} ({:+.2}%)",
        100.0 * (slope / expect - 1.0)
    );
    assert!(
        (slope / expect - 1.0).abs() <= 0.05,
        "pressure slope {slope} vs ρ̄g {expect}"
    );
    let c = scene.params.sound_speed();
    let tol = g * HEIGHT / (c * c) + 0.01;
    let worst = (0..sim.len())
        .filter(|&i| surface - snap.pos[i].y > scene.params.h)
        .map(|i| (snap.density[i] / scene.params.rest_density - 1.0).abs())
        .fold(0.0f32, f32::max);
    println!("interior |ρ/ρ0 − 1| ≤ {worst:.4} (tolerance {tol:.4})");
    assert!(worst <= tol, "interior density off by {worst}");
}

#[test]
fn gpu_dam_break_front_matches_martin_moyce() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device);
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
