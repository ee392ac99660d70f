//! Issue 13's "same physics as the mirrors": the default dam break with its tank given as a
//! mesh container (Akinci boundary particles, no mirror walls) keeps the surge front of
//! Martin & Moyce (1952), as the mirror-wall run of `dam_break_cpu.rs` does.

use glam::Vec3;
use sph_core::geometry::TriMesh;
use sph_core::reference::CpuSolver;
use sph_core::scene::{FluidSide, Obstacle, Scene};
use sph_suite::validation::{compare_front, surge_front, MARTIN_MOYCE_FRONT};

#[test]
fn dam_break_in_a_mesh_tank_matches_martin_moyce() {
    let mut scene = Scene::builtin("dam_break").unwrap();
    let fitted = scene.particles().unwrap().len();
    let tank = (scene.params.box_min, scene.params.box_max);
    // The box only bounds the particles now: two spacings beyond the tank on every side, no
    // mirror walls; the tank is a mesh that keeps the fluid inside.
    let margin = Vec3::splat(2.0 * scene.params.spacing);
    scene.params.box_min = tank.0 - margin;
    scene.params.box_max = tank.1 + margin;
    scene.params.wall_correction = false;
    scene.obstacles.push(Obstacle::from_mesh(
        "tank",
        TriMesh::cuboid(tank.0, tank.1),
        FluidSide::Inside,
    ));
    let mut solver = CpuSolver::new(&scene).unwrap();
    assert_eq!(solver.len(), fitted, "the column is the mirror-wall run's");
    let boundary = solver.boundary().unwrap().len();

    let a = 0.1f64; // the column's width
    let g = scene.params.gravity.length() as f64;
    let t_scale = (2.0 * g / a).sqrt(); // T = n t √(g/a), n = √2
    let every = ((0.05 / t_scale) / solver.derived().dt as f64)
        .round()
        .max(1.0) as u64;
    let mut front = vec![];
    let mut leaks = vec![];
    loop {
        let snap = solver.snapshot();
        let z = surge_front(&snap.pos, &snap.neighbours, tank.0.x) as f64 / a;
        let t = solver.time() * t_scale;
        front.push((t, z));
        // How far any particle got out of the tank through its mesh walls.
        for p in &snap.pos {
            let out = (tank.0 - *p).max(*p - tank.1).max_element();
            if out > 0.0 {
                leaks.push((t, out, *p));
            }
        }
        if t > 3.35 {
            break;
        }
        solver.run(every);
    }
    let r = compare_front(&front, &MARTIN_MOYCE_FRONT, 0.8, 3.0);
    println!(
        "{fitted} fluid and {boundary} boundary particles; mesh tank vs Martin & Moyce: {r:?}"
    );
    for (t, z) in front.iter().step_by(6) {
        println!("T {t:.2} Z {z:.3}");
    }
    // Measured (4800 fluid, 22 804 boundary particles): mean error 4.0%, max 8.7%, 12
    // points; one sample 7e-9 m past the z = 0.03 face (f32 rounding of the face itself).
    let deepest = leaks.iter().fold(0.0f32, |d, l| d.max(l.1));
    println!(
        "{} samples outside the tank, the deepest {deepest} m",
        leaks.len()
    );
    assert!(
        deepest <= 1e-4 * scene.params.spacing,
        "particles left the tank: {:?}",
        &leaks[..leaks.len().min(5)]
    );
    assert!(r.points >= 12, "too few points compared: {r:?}");
    assert!(
        r.mean_error <= 0.05,
        "mean error {:.3}: {r:?}",
        r.mean_error
    );
    assert!(r.max_error <= 0.15, "max error {:.3}: {r:?}", r.max_error);
}
