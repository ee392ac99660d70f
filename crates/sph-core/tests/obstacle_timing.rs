//! Obstacle timing (issue 13's validation) in `dam_break_obstacle`, SPHERIC benchmark 2, on
//! the CPU reference: the surge front reaches the box when Martin & Moyce's (1952) front
//! says a front reaches that distance, and the force of the fluid on the box peaks after.

use sph_core::experiments::MARTIN_MOYCE_FRONT;
use sph_core::glam::Vec3;
use sph_core::measures::surge_front;
use sph_core::reference::CpuSolver;
use sph_core::scene::Scene;

/// The tank's far wall, which the column stands against \[m\].
const WALL: f32 = 3.22;
/// The column's width a \[m\].
const A: f64 = 1.228;
/// The box's upstream face \[m\].
const FACE: f64 = 0.6635 + 0.161;

/// T of Martin & Moyce's front at Z (linear between their points).
fn martin_moyce_time(z: f64) -> f64 {
    let w = MARTIN_MOYCE_FRONT
        .windows(2)
        .find(|w| w[0].1 <= z && z <= w[1].1)
        .expect("Z within the table");
    let ((t0, z0), (t1, z1)) = (w[0], w[1]);
    t0 + (t1 - t0) * (z - z0) / (z1 - z0)
}

#[test]
fn the_front_reaches_the_box_on_martin_and_moyces_time_and_the_force_peaks_after() {
    let n = std::env::var("SPH_TIMING_PARTICLES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(6000);
    let scene = Scene::builtin("dam_break_obstacle")
        .unwrap()
        .with_particles(n);
    let mut s = CpuSolver::new(&scene).unwrap();
    let (dt, dx) = (s.derived().dt as f64, s.params().spacing);
    // The fluid's body (5 neighbours or more: spray left out) within Δx of the box's
    // upstream face, in front of it: the front has reached the box. (The lattice's first
    // row stands ½ Δx from a wall.)
    let touching = |s: &CpuSolver| {
        let snap = s.snapshot();
        snap.pos.iter().zip(&snap.neighbours).any(|(p, &k)| {
            k >= 5 && (p.x as f64) < FACE + dx as f64 && p.y < 0.161 && p.z > 0.2985 && p.z < 0.7015
        })
    };
    // The front beside the box (its z span and h either side left out), where it runs on
    // unhindered: VALIDATION.md's measure, the 99.5th percentile over the fluid body of
    // the distance from the far wall. Reported, not asserted (see below).
    let h = s.params().h;
    let side_front = |s: &CpuSolver| {
        let snap = s.snapshot();
        let (mirrored, neighbours): (Vec<Vec3>, Vec<u32>) = snap
            .pos
            .iter()
            .zip(&snap.neighbours)
            .filter(|(p, _)| p.z < 0.2985 - h || p.z > 0.7015 + h)
            .map(|(p, &k)| (Vec3::new(WALL - p.x, p.y, p.z), k))
            .unzip();
        surge_front(&mirrored, &neighbours, 0.0) as f64
    };
    let reach = WALL as f64 - FACE;
    let (mut contact, mut side_arrival, mut last) = (None, None, (0.0, side_front(&s)));
    let (mut peak, mut peak_at, mut before) = (0.0f64, 0.0, 0.0f64);
    while s.time() < 0.9 {
        s.run((0.005 / dt).ceil() as u64);
        let t = s.time();
        let f = s.obstacle_forces()[0].total();
        assert!(f.is_finite(), "t = {t}: {f:?}");
        if contact.is_none() {
            if touching(&s) {
                contact = Some(0.5 * (last.0 + t));
            } else {
                before = before.max(f.length());
            }
        }
        let x = side_front(&s);
        if side_arrival.is_none() && x >= reach {
            side_arrival = Some(last.0 + (t - last.0) * (reach - last.1) / (x - last.1));
        }
        if -f.x > peak {
            (peak, peak_at) = (-f.x, t);
        }
        last = (t, x);
    }
    let arrival = contact.expect("the front reached the box");
    // Martin & Moyce's n² = 2 front in the variables the project draws it in (`sph plot`):
    // Z = x/a against T = t √(2g/a), a the column's width. The SPHERIC column is lower
    // (H/a = 0.45), so this reads the check in those variables; Kleefsman et al.
    // saw the water reach the box at about 0.4 s.
    let predicted = martin_moyce_time(reach / A) / (2.0 * 9.81 / A).sqrt();
    println!(
        "{} particles (Δx {dx:.4} m): the fluid reaches the box (Z = {:.3}) at {arrival:.4} s, Martin & Moyce {predicted:.4} s ({:+.1}%); the front beside the box passes it at {side_arrival:?} s; force before contact at most {before:.2} N, peak −F_x {peak:.1} N at {peak_at:.3} s",
        s.len(),
        reach / A,
        100.0 * (arrival / predicted - 1.0)
    );
    // Measured (5500 particles, the default): 0.4249 s against 0.4216 s (+0.8%); the 99.5th percentile
    // beside the box, which leaves the thin leading tongue out, passes at 0.4685 s.
    assert!(
        (arrival / predicted - 1.0).abs() < 0.05,
        "arrival {arrival} s against {predicted} s"
    );
    // Nothing pushes on the box before the fluid comes (the boundary's reach is h from
    // its particles, ½ Δx behind the face), and the push peaks after the impact.
    assert!(
        before < 0.01 * peak,
        "{before} N before contact, peak {peak} N"
    );
    assert!(
        peak_at > arrival,
        "the force peaks at {peak_at} s, the front arrives at {arrival} s"
    );
    // The surge pushes the box downstream (−x): ½ ρ u² over its 0.403 × 0.161 m² face at
    // u ≈ 2 √(g H) is about 700 N.
    assert!(peak > 300.0 && peak < 3000.0, "{peak}");
}
