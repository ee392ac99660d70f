//! No leakage (issue 13's validation): the built-in scenes with meshes, rescaled to a few
//! thousand particles, run on the CPU reference to their first impacts, and at every frame
//! not one fluid particle is inside an obstacle, outside a container or outside the box.
//!
//! The inside test here is the meshes' generalised winding number (the solid angle the
//! surface subtends, over 4π: 1 inside a closed outward mesh, 0 outside; Jacobson et al.
//! 2013), summed over the triangles of the mesh placed at the frame's time, in f64: it shares
//! nothing with the solver's parry3d queries or its guard.

use sph_core::geometry::TriMesh;
use sph_core::glam::Vec3;
use sph_core::reference::CpuSolver;
use sph_core::scene::{FluidSide, Scene};

/// Frames (every `every` steps, the first at the start) until `steps`; at each, the
/// particles that are on the wrong side of a mesh or outside the box must be none.
fn run_checking(scene: &Scene, steps: u64, every: u64) -> (usize, u64) {
    let geometry = scene.geometry().unwrap();
    let mut s = CpuSolver::new(scene).unwrap();
    let p = *s.params();
    let mut frames = 0;
    loop {
        let t = s.time();
        let snap = s.snapshot();
        for (placed, side) in &geometry.obstacles {
            let mesh = match placed.motion {
                Some(m) => {
                    let pose = m.pose(t);
                    TriMesh::new(
                        placed
                            .mesh
                            .vertices
                            .iter()
                            .map(|&v| pose.apply(v))
                            .collect(),
                        placed.mesh.triangles.clone(),
                    )
                }
                None => placed.mesh.clone(),
            };
            let (lo, hi) = mesh.bounds().unwrap();
            let wrong: Vec<(usize, f64)> = snap
                .pos
                .iter()
                .enumerate()
                .filter_map(|(i, &x)| {
                    let in_box = x.cmpge(lo).all() && x.cmple(hi).all();
                    let w = if in_box { mesh.winding_number(x) } else { 0.0 };
                    let inside = w > 0.5;
                    let bad = match side {
                        FluidSide::Outside => inside,
                        FluidSide::Inside => !inside,
                    };
                    bad.then_some((i, w))
                })
                .collect();
            assert!(
                wrong.is_empty(),
                "{}: t = {t:.4} s (step {}): {} particles on the wrong side of {}, e.g. {:?} at {:?}",
                scene.name,
                s.steps(),
                wrong.len(),
                placed.label,
                wrong[0],
                snap.pos[wrong[0].0]
            );
        }
        let outside = snap
            .pos
            .iter()
            .filter(|x| !(x.cmpge(p.box_min).all() && x.cmple(p.box_max).all()))
            .count();
        assert_eq!(outside, 0, "{}: t = {t:.4} s: outside the box", scene.name);
        for f in s.obstacle_forces() {
            assert!(f.total().is_finite(), "{}: t = {t}: {f:?}", scene.name);
        }
        frames += 1;
        if s.steps() >= steps {
            break;
        }
        s.run(every);
    }
    println!(
        "{}: {} particles, {} boundary, {frames} frames to t = {:.3} s, {} put back by the guard",
        scene.name,
        s.len(),
        s.boundary().map_or(0, |b| b.len()),
        s.time(),
        s.kept_out()
    );
    (frames, s.kept_out())
}

#[test]
fn the_winding_number_tells_inside_from_outside() {
    let c = TriMesh::cylinder(Vec3::new(0.2, 0.01, 0.2), 0.18, 0.37, 64);
    for (p, inside) in [
        (Vec3::new(0.2, 0.2, 0.2), true),
        (Vec3::new(0.37, 0.05, 0.2), true),
        (Vec3::new(0.39, 0.05, 0.2), false),
        (Vec3::new(0.2, 0.005, 0.2), false),
        (Vec3::new(0.33, 0.3, 0.33), false),
    ] {
        let w = c.winding_number(p);
        assert!(
            (w - if inside { 1.0 } else { 0.0 }).abs() < 1e-9,
            "{p:?}: {w}"
        );
    }
}

#[test]
fn dam_break_obstacle_leaks_nothing() {
    // 3000 particles (Δx 56 mm): the front reaches the box at about 0.3 s.
    let scene = Scene::builtin("dam_break_obstacle")
        .unwrap()
        .with_particles(3000);
    let dt = CpuSolver::new(&scene).unwrap().derived().dt as f64;
    let (frames, _) = run_checking(&scene, (0.45 / dt) as u64, 10);
    assert!(frames > 40);
}

#[test]
fn wave_tank_leaks_nothing() {
    // The paddle's first stroke forward and back (half a period) and the wave it sends.
    let scene = Scene::builtin("wave_tank").unwrap().with_particles(3000);
    let dt = CpuSolver::new(&scene).unwrap().derived().dt as f64;
    let (frames, _) = run_checking(&scene, (0.5 / dt) as u64, 10);
    assert!(frames > 40);
}

#[test]
fn stirrer_leaks_nothing() {
    // A quarter turn of the blade.
    let scene = Scene::builtin("stirrer").unwrap().with_particles(3000);
    let dt = CpuSolver::new(&scene).unwrap().derived().dt as f64;
    let (frames, _) = run_checking(&scene, (0.75 / dt) as u64, 20);
    assert!(frames > 40);
}

#[test]
fn torus_drop_leaks_nothing() {
    // The ring falls 0.1 m at 1 m/s and more: it meets the pool at about 0.07 s.
    let scene = Scene::builtin("torus_drop").unwrap().with_particles(2500);
    let dt = CpuSolver::new(&scene).unwrap().derived().dt as f64;
    let (frames, _) = run_checking(&scene, (0.15 / dt) as u64, 10);
    assert!(frames > 40);
}
