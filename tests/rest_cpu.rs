//! A column of water at rest (VALIDATION.md "Rest / hydrostatic column", issue 6): the default
//! consistent formulation settles and holds hydrostatic pressure; the classic one is documented
//! to heat up.

use glam::Vec3;
use sph_core::scene::{Block, Scene};
use sph_core::{reference::CpuSolver, Formulation, SimParams};
use sph_suite::validation::linear_fit;

const DX: f32 = 0.005;
const HEIGHT: f32 = 0.12;
const WIDTH: f32 = 0.06;

/// A quasi-2D column 12 × 24 × 6 particles in a box twice its height.
fn column(formulation: Formulation) -> Scene {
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
            formulation,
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

/// Surface height: the highest particle with ≥ 5 neighbours, plus half a spacing.
fn surface(pos: &[Vec3], nb: &[u32]) -> f32 {
    pos.iter()
        .zip(nb)
        .filter(|(_, &n)| n >= 5)
        .map(|(p, _)| p.y)
        .fold(0.0, f32::max)
        + 0.5 * DX
}

#[test]
fn resting_column_holds_hydrostatic_pressure() {
    let scene = column(Formulation::Consistent);
    let mut s = CpuSolver::new(&scene).unwrap();
    let g = 9.81f32;
    let settle = (7.0 * (HEIGHT / g).sqrt()).max(1.0) as f64;
    let mut ke_peak = 0.0f64;
    while s.time() < settle {
        s.run(50);
        let d = s.diagnostics();
        d.check_guards(&scene.params, HEIGHT).unwrap();
        ke_peak = ke_peak.max(d.kinetic_energy);
    }
    let d = s.diagnostics();
    let snap = s.snapshot();
    let h_now = surface(&snap.pos, &snap.neighbours);
    println!(
        "after {:.2} s: KE {:.3e} (peak {:.3e}), v_max {:.4}, surface {h_now:.4}, on wall {}",
        s.time(),
        d.kinetic_energy,
        ke_peak,
        d.v_max,
        d.on_wall
    );

    assert_eq!(d.outside_box, 0);
    assert!(
        d.kinetic_energy <= 0.01 * ke_peak,
        "KE {} > 1% of its peak {}",
        d.kinetic_energy,
        ke_peak
    );
    let v_lim = 0.05 * (g * HEIGHT).sqrt();
    assert!(d.v_max <= v_lim, "v_max {} > {v_lim}", d.v_max);
    assert!(
        (h_now / HEIGHT - 1.0).abs() <= 0.05,
        "surface at {h_now}, started at {HEIGHT}"
    );
    assert!(
        (d.on_wall as f64) < 0.05 * s.len() as f64,
        "{} of {} particles sit on a wall",
        d.on_wall,
        s.len()
    );

    // Pressure against depth, away from the floor and the surface.
    let (mut depth, mut p, mut rho) = (vec![], vec![], vec![]);
    for i in 0..s.len() {
        let y = snap.pos[i].y;
        let z = h_now - y;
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

    // Interior density (more than h below the surface) within 1% of ρ0 (issue 6; VALIDATION.md
    // allows g H / c² + 1%).
    let rho0 = scene.params.rest_density;
    let tol = 0.01;
    let worst = (0..s.len())
        .filter(|&i| h_now - snap.pos[i].y > scene.params.h)
        .map(|i| (snap.density[i] / rho0 - 1.0).abs())
        .fold(0.0f32, f32::max);
    println!("interior |ρ/ρ0 − 1| ≤ {worst:.4} (tolerance {tol:.4})");
    assert!(worst <= tol, "interior density off by {worst}");
}
