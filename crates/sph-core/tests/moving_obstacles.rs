//! Moving obstacles on the CPU reference: the boundary particles are where the analytic motion
//! puts them (positions and velocities, at several times), a plate sliding in its own plane
//! drags the fluid next to it as a viscous wall does, the stirrer's turning blade spins the
//! water its way, and the force history stays finite.

use sph_core::geometry::{Motion, Transform, TriMesh};
use sph_core::glam::{DVec3, Vec3};
use sph_core::reference::CpuSolver;
use sph_core::scene::{FluidSide, Obstacle, Scene};
use std::path::Path;

const POOL: &str = r#"
name = "stirred_pool"
[params]
spacing = 0.01
h = 0.02
stiffness = 196.2    # (10 √(2 g H))², H = 0.1 m
viscosity = 0.05
box_max = [0.3, 0.14, 0.12]
[[block]]
min = [0.0, 0.0, 0.0]
max = [0.3, 0.1, 0.12]
"#;

/// The point `x0` turned by `angle` about the vertical axis through `c` (right-hand rule
/// about +y: x goes toward −z), written out rather than taken from the library.
fn about_y(x0: Vec3, c: Vec3, angle: f64) -> Vec3 {
    let (s, co) = angle.sin_cos();
    let r = (x0 - c).as_dvec3();
    let turned = DVec3::new(co * r.x + s * r.z, r.y, -s * r.x + co * r.z);
    (c.as_dvec3() + turned).as_vec3()
}

#[test]
fn boundary_particles_follow_the_analytic_motion() {
    let mut scene = Scene::from_toml(POOL, Path::new("stirred_pool.toml")).unwrap();
    // A paddle turning about the vertical axis through the pool's middle at 60°/s, and a
    // block sliding to and fro along x beside it (A = 2 cm, T = 0.5 s), close enough for
    // their samples to meet: the volumes are recomputed.
    let axis_point = Vec3::new(0.1, 0.0, 0.06);
    let rate = 60.0f32;
    let paddle = TriMesh::cuboid(Vec3::new(0.06, 0.02, 0.048), Vec3::new(0.14, 0.12, 0.072));
    scene.obstacles.push(
        Obstacle::from_mesh("paddle", paddle, FluidSide::Outside).with_motion(Motion::Rotation {
            axis: Vec3::new(0.0, 3.0, 0.0),
            center: axis_point,
            rate,
        }),
    );
    let (amplitude, period) = (0.02f32, 0.5f32);
    let slider = TriMesh::cuboid(Vec3::ZERO, Vec3::new(0.04, 0.04, 0.04));
    scene.obstacles.push(
        Obstacle::from_mesh("slider", slider, FluidSide::Outside)
            .placed(Transform {
                translate: Vec3::new(0.16, 0.02, 0.04),
                ..Transform::default()
            })
            .with_motion(Motion::Sine {
                axis: Vec3::X,
                amplitude,
                period,
            }),
    );
    let mut s = CpuSolver::new(&scene).unwrap();
    let b0 = s.boundary().unwrap().clone();
    assert!(b0.is_moving());
    let counts = b0.counts();
    let dt = s.derived().dt as f64;
    let mut sorted0: Vec<[u32; 3]> = b0
        .pos
        .iter()
        .map(|p| p.to_array().map(f32::to_bits))
        .collect();
    sorted0.sort_unstable();
    let mut psi_changed = false;
    for stop in [0.05, 0.13, 0.31] {
        s.run(((stop - s.time()) / dt).round() as u64);
        let t = s.time();
        let b = s.boundary().unwrap();
        assert_eq!(b.time, t);
        assert_eq!(b.counts(), counts);
        // The places at t = 0 are the particles' initial places, the same set.
        let mut rest: Vec<[u32; 3]> = b
            .rest
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        rest.sort_unstable();
        assert_eq!(rest, sorted0, "t = {t}");
        let (mut worst_x, mut worst_v) = (0.0f32, 0.0f32);
        let w = std::f64::consts::TAU / period as f64;
        for k in 0..b.len() {
            let x0: Vec3 = b.rest[k].into();
            let (x, v) = if b.body[k] == 0 {
                let angle = (rate as f64).to_radians() * t;
                let x = about_y(x0, axis_point, angle);
                // ω × (x − c), ω = ω ŷ.
                let r = x - axis_point;
                let om = (rate as f64).to_radians() as f32;
                (x, Vec3::new(om * r.z, 0.0, -om * r.x))
            } else {
                let d = amplitude as f64 * (w * t).sin();
                let u = amplitude as f64 * w * (w * t).cos();
                (x0 + Vec3::X * d as f32, Vec3::X * u as f32)
            };
            worst_x = worst_x.max((Vec3::from(b.pos[k]) - x).length());
            worst_v = worst_v.max((Vec3::from(b.vel[k]) - v).length());
        }
        println!("t = {t:.4}: |Δx| ≤ {worst_x:e} m, |Δv| ≤ {worst_v:e} m/s");
        assert!(worst_x < 1e-6, "t = {t}: {worst_x}");
        assert!(worst_v < 1e-5, "t = {t}: {worst_v}");
        // The paddle has turned: its far end is not where it started.
        assert!(
            b.pos
                .iter()
                .zip(&b.rest)
                .any(|(x, x0)| (*x - *x0).length() > 0.01),
            "t = {t}"
        );
        // Stored in cell order again.
        let grid = s.grid();
        let hashes: Vec<u32> = b.pos.iter().map(|p| grid.hash_of((*p).into())).collect();
        assert!(hashes.windows(2).all(|w| w[0] <= w[1]), "t = {t}");
        // Ψ_b of each particle, by its place at t = 0, against its value at t = 0.
        for k in 0..b.len() {
            let j = b0.pos.iter().position(|p| *p == b.rest[k]).unwrap();
            psi_changed |= (b.psi[k] - b0.psi[j]).abs() > 1e-3 * b0.psi[j];
        }
        for f in s.obstacle_forces() {
            assert!(f.total().is_finite(), "t = {t}: {f:?}");
        }
    }
    // The bodies came near each other: some volumes changed, as they must.
    assert!(psi_changed);
}

/// A pool with a thin plate spanning it across z at mid depth; `velocity` moves it along x.
fn plate_pool(velocity: f32) -> Scene {
    let mut scene = Scene::from_toml(POOL, Path::new("plate_pool.toml")).unwrap();
    let plate = TriMesh::cuboid(Vec3::new(0.06, 0.035, 0.0), Vec3::new(0.22, 0.06, 0.12));
    let mut o = Obstacle::from_mesh("plate", plate, FluidSide::Outside);
    if velocity != 0.0 {
        o = o.with_motion(Motion::Velocity {
            velocity: Vec3::new(velocity, 0.0, 0.0),
        });
    }
    scene.obstacles.push(o);
    scene
}

#[test]
fn a_sliding_plate_drags_the_fluid_next_to_it() {
    // Stokes' first problem: a plate set sliding at U in fluid at rest feels a shear stress
    // μ U / √(π ν t) on each face, so by time t the fluid has received, through its two
    // faces of area A, the momentum P = 4 A U √(μ ρ t / π).
    let u = 0.05f32;
    let mut moving = CpuSolver::new(&plate_pool(u)).unwrap();
    let mut still = CpuSolver::new(&plate_pool(0.0)).unwrap();
    let dt = moving.derived().dt as f64;
    assert_eq!(dt, still.derived().dt as f64);
    let p = *moving.params();
    let (area, mu, rho) = (0.16 * 0.12, p.viscosity as f64, p.rest_density as f64);
    let steps = (0.3 / dt).round() as u64;
    let (mut impulse_friction, mut impulse) = (0.0f64, DVec3::ZERO);
    for _ in 0..steps {
        moving.step();
        still.step();
        let f = moving.obstacle_forces()[0];
        assert!(f.total().is_finite());
        impulse_friction += f.friction.x * dt;
        impulse += f.total() * dt;
    }
    let t = moving.time();
    let stokes = 4.0 * area * u as f64 * (mu * rho * t / std::f64::consts::PI).sqrt();
    // The fluid's x momentum, less what the same pool with the plate at rest has (the
    // start's ringing and the jitter).
    let px = moving.diagnostics().momentum.x - still.diagnostics().momentum.x;
    // Mean x velocity of the fluid within 1.5 Δx above and below the plate's faces, against
    // the fluid over the plate but more than h above it.
    let snap = moving.snapshot();
    let lo_x = 0.06 + u * t as f32;
    let (mut near, mut far) = ((0.0f64, 0usize), (0.0f64, 0usize));
    for (x, v) in snap.pos.iter().zip(&snap.vel) {
        let over = x.x > lo_x + 0.02 && x.x < lo_x + 0.14;
        let gap = (x.y - 0.06).max(0.035 - x.y);
        if over && gap > 0.0 && gap < 0.015 {
            near.0 += v.x as f64;
            near.1 += 1;
        } else if over && x.y > 0.085 {
            far.0 += v.x as f64;
            far.1 += 1;
        }
    }
    let (near_v, far_v) = (near.0 / near.1 as f64, far.0 / far.1 as f64);
    println!(
        "t = {t:.3} s: friction impulse on the plate {impulse_friction:.3e} N·s, total {impulse:?}, fluid P_x {px:.3e} (moving less still), Stokes {stokes:.3e}; mean v_x near the faces {near_v:.4} m/s ({} particles), far {far_v:.4} m/s ({})",
        near.1, far.1
    );
    // The fluid drags the plate back, by Stokes' impulse within the order of magnitude.
    // Measured (about 3100 fluid particles, 0.3 s): 0.28 of Stokes. Less than Stokes because the
    // body is one layer of boundary particles moving with it, where a mirror wall's image
    // is a whole half-space of fluid moving against the fluid: the fluid's viscosity sum
    // meets one layer of wall where the no-slip condition needs a support's depth.
    assert!(impulse_friction < 0.0);
    let ratio = -impulse_friction / stokes;
    assert!(
        (0.15..3.0).contains(&ratio),
        "friction impulse / Stokes = {ratio}"
    );
    // In the closed box the fluid flows back around the plate it makes room for: its
    // momentum is about −ρ V U (V the plate's volume), whatever the friction.
    let displaced = -rho * 0.16 * 0.025 * 0.12 * u as f64;
    assert!(
        (0.6..1.4).contains(&(px / displaced)),
        "P_x {px} against −ρ V U = {displaced}"
    );
    // Over that back flow, the layer next to the faces is carried forward with the plate
    // (by a fair part of U); the fluid more than h above it is not.
    let carried = near_v - far_v;
    assert!(far_v < 0.0, "{far_v}");
    assert!(carried > 0.3 * u as f64 && carried < u as f64, "{carried}");
}

/// The fluid's angular momentum about the stirrer's axis (vertical, through x = z = 0.2 m)
/// \[kg·m²/s\].
fn spin(s: &CpuSolver) -> f64 {
    let snap = s.snapshot();
    let m = s.derived().mass as f64;
    snap.pos
        .iter()
        .zip(&snap.vel)
        .map(|(x, v)| {
            let (rx, rz) = (x.x as f64 - 0.2, x.z as f64 - 0.2);
            // (r × v)_y = r_z v_x − r_x v_z.
            m * (rz * v.x as f64 - rx * v.z as f64)
        })
        .sum()
}

#[test]
fn the_turning_blade_spins_the_water_its_way() {
    let turning = Scene::builtin("stirrer").unwrap().with_particles(3000);
    let mut standing = turning.clone();
    standing.obstacles[0].motion = None;
    let (mut a, mut b) = (
        CpuSolver::new(&turning).unwrap(),
        CpuSolver::new(&standing).unwrap(),
    );
    let steps = (0.3 / a.derived().dt as f64) as u64;
    let mut spins = Vec::new();
    for _ in 0..3 {
        a.run(steps / 3);
        b.run(steps / 3);
        spins.push((spin(&a), spin(&b)));
    }
    // Scales: the water of the blade's disc (radius R = 0.12 m, 0.09 m deep below the
    // surface's reach) turning with the blade holds ½ M R² ω; all the tank's water turning
    // as a solid with it, ρ d L⁴/6 ω (L = 0.4 m, d = 0.12 m).
    let omega = 120f64.to_radians();
    let disc = 1000.0 * std::f64::consts::PI * 0.12f64.powi(2) * 0.09;
    let disc_spin = 0.5 * disc * 0.12f64.powi(2) * omega;
    let solid_spin = 1000.0 * 0.12 * 0.4f64.powi(4) / 6.0 * omega;
    println!("spin (turning, standing) at 0.1, 0.2, 0.3 s: {spins:?} kg·m²/s; the disc turning with the blade {disc_spin:.4}, the tank's water as a solid {solid_spin:.4}");
    // +y by the right-hand rule, growing; far more than the standing blade's noise. Measured
    // (2751 particles): 0.042, 0.062, 0.070 (1.1× the disc's) against the standing blade's
    // 0.006, −0.002, 0.001.
    assert!(spins.windows(2).all(|w| w[1].0 > w[0].0), "{spins:?}");
    let (last, noise) = spins[2];
    assert!(
        last > 0.3 * disc_spin && last < 3.0 * disc_spin && last < solid_spin,
        "{last} against {disc_spin} and {solid_spin}"
    );
    assert!(noise.abs() < 0.1 * last, "{noise} against {last}");
}
