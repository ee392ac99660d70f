//! The dam break of Martin & Moyce (1952) on the CPU reference, both formulations
//! (VALIDATION.md: a = 20 Δx, quasi-2D, the front within 15% everywhere on T ∈ [0.8, 3.0]).

use sph_core::{reference::CpuSolver, scene::Scene, Formulation};
use sph_suite::validation::{
    column_height, compare_front, surge_front, FrontReport, KOSHIZUKA_OKA_FRONT,
    MARTIN_MOYCE_FRONT, MARTIN_MOYCE_HEIGHT,
};

/// Sampled history of a run: (T, Z) of the front and (τ, η) of the residual column.
struct History {
    front: Vec<(f64, f64)>,
    height: Vec<(f64, f64)>,
}

/// Runs the built-in dam break to T = 3.35.
fn history(formulation: Formulation) -> History {
    let mut scene = Scene::builtin("dam_break").unwrap();
    scene.params.formulation = formulation;
    let a = 0.1f64; // the column's width in the built-in scene
    let g = scene.params.gravity.length() as f64;
    let mut solver = CpuSolver::new(&scene).unwrap();
    let t_scale = (2.0 * g / a).sqrt(); // T = n t √(g/a), n = √2
    let dt = solver.derived().dt as f64;
    let every = ((0.05 / t_scale) / dt).round().max(1.0) as u64;
    let mut h = History {
        front: vec![],
        height: vec![],
    };
    let dx = scene.params.spacing;
    loop {
        let snap = solver.snapshot();
        let z = surge_front(&snap.pos, &snap.neighbours, scene.params.box_min.x) as f64 / a;
        let t = solver.time() * t_scale;
        h.front.push((t, z));
        let y = column_height(&snap.pos, &snap.neighbours, 0.0, 0.0, 2.0 * dx) + 0.5 * dx;
        h.height.push((t / 2f64.sqrt(), y as f64 / (2.0 * a)));
        let d = solver.diagnostics();
        d.check_guards(&scene.params, 0.2).unwrap();
        if t > 3.35 {
            break;
        }
        solver.run(every);
    }
    h
}

fn check(name: &str, r: &FrontReport, max: f64, mean: f64, points: usize) {
    println!("{name}: {r:?}");
    assert!(r.points >= points, "{name}: too few points compared: {r:?}");
    assert!(
        r.max_error <= max,
        "{name}: max error {:.3} > {max}: {r:?}",
        r.max_error
    );
    assert!(
        r.mean_error <= mean,
        "{name}: mean error {:.3} > {mean}: {r:?}",
        r.mean_error
    );
    assert!(
        r.slope <= 2.0,
        "{name}: front faster than Ritter's ideal: {r:?}"
    );
}

#[test]
fn dam_break_front_matches_martin_moyce_and_koshizuka_oka() {
    let h = history(Formulation::Consistent);
    for (t, z) in h.front.iter().step_by(6) {
        println!("T {t:.2} Z {z:.3}");
    }
    let s = &h.front;
    check(
        "consistent vs Martin & Moyce",
        &compare_front(s, &MARTIN_MOYCE_FRONT, 0.8, 3.0),
        0.15,
        0.05,
        12,
    );
    check(
        "consistent vs Koshizuka & Oka",
        &compare_front(s, &KOSHIZUKA_OKA_FRONT, 0.8, 3.0),
        0.15,
        0.08,
        5,
    );
    // The residual column at the wall against Martin & Moyce's heights over τ ≤ 2.3, with the
    // same one-time-shift allowance for the gate release.
    let r = compare_front(&h.height, &MARTIN_MOYCE_HEIGHT, 0.5, 2.3);
    println!("residual column vs Martin & Moyce: {r:?}");
    assert!(
        r.points >= 9 && r.mean_error <= 0.08 && r.max_error <= 0.15,
        "residual column height: {r:?}"
    );
}

#[test]
fn classic_dam_break_front_matches_martin_moyce() {
    let s = &history(Formulation::Classic).front;
    check(
        "classic vs Martin & Moyce",
        &compare_front(s, &MARTIN_MOYCE_FRONT, 0.8, 3.0),
        0.15,
        0.08,
        12,
    );
}
