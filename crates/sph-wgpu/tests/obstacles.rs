//! Mesh obstacles on the GPU against the CPU reference (`sph_core::reference::boundary`), on
//! lavapipe: each boundary stage's output at the first evaluation (a pool around a static box,
//! and the stirrer's turning blade), whole steps, the bodies' forces, the keep-out on
//! particles pushed into a body, and a dam break onto the box with no particle ever inside it
//! (an inside test that shares nothing with either solver).

mod common;

use common::{gpu, Rng};
use sph_core::geometry::TriMesh;
use sph_core::glam::{Vec3, Vec3A};
use sph_core::reference::{keep_out, Constants, CpuSolver};
use sph_core::scene::{FluidSide, Scene};
use sph_wgpu::{BoundaryStage, GpuBoundaryParticle, GpuContext, Pipelines, Simulation};

/// `dam_break_obstacle` with its water moved around the box, so that every boundary term is
/// at work from the first step (the built-in's column reaches the box at 0.4 s).
fn pool_around_box(n: usize) -> Scene {
    let mut s = Scene::builtin("dam_break_obstacle").unwrap();
    s.blocks[0].min = Vec3::new(0.45, 0.0, 0.1);
    s.blocks[0].max = Vec3::new(1.05, 0.3, 0.9);
    s.with_particles(n)
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn bits3(v: impl IntoIterator<Item = [f32; 3]>) -> Vec<u32> {
    v.into_iter().flatten().map(f32::to_bits).collect()
}

fn arr(v: &[Vec3A]) -> Vec<[f32; 3]> {
    v.iter().map(|x| x.to_array()).collect()
}

/// The first index where two equally long lists differ, for messages.
fn first_difference<T: PartialEq>(a: &[T], b: &[T]) -> Option<usize> {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).position(|(x, y)| x != y)
}

fn assert_same<T: PartialEq + std::fmt::Debug>(what: &str, gpu: &[T], cpu: &[T]) {
    if let Some(k) = first_difference(gpu, cpu) {
        panic!(
            "{what}: GPU and CPU differ first at {k}: {:?} against {:?}",
            gpu[k], cpu[k]
        );
    }
}

/// Every boundary stage's output on the GPU equals its CPU twin's at the solver's current
/// state, bit for bit, in the order the stages run (so the first failure names the stage).
fn assert_boundary_state_equal(ctx: &GpuContext, sim: &Simulation, cpu: &CpuSolver, what: &str) {
    let (d, q) = (&ctx.device, &ctx.queue);
    let b = cpu.boundary().expect("a scene with obstacles");
    let gb: Vec<GpuBoundaryParticle> = sim.read_boundary(d, q).unwrap();
    assert_eq!(gb.len(), b.len(), "{what}: boundary particles");
    // Placed and sorted (boundary_place and the sort, or the host's upload).
    assert_same(
        &format!("{what}: boundary positions"),
        &bits3(gb.iter().map(|p| p.pos)),
        &bits3(arr(&b.pos)),
    );
    assert_same(
        &format!("{what}: boundary velocities"),
        &bits3(gb.iter().map(|p| p.vel)),
        &bits3(arr(&b.vel)),
    );
    let cells = sim.read_boundary_cells(d, q).unwrap();
    let (start, end): (Vec<u32>, Vec<u32>) = cells.iter().map(|c| (c[0], c[1])).unzip();
    assert_same(
        &format!("{what}: boundary cell starts"),
        &start,
        &b.index.cell_start,
    );
    assert_same(
        &format!("{what}: boundary cell ends"),
        &end,
        &b.index.cell_end,
    );
    let psi: Vec<f32> = gb.iter().map(|p| p.psi).collect();
    assert_same(&format!("{what}: Ψ_b"), &bits(&psi), &bits(&b.psi));
    let body: Vec<u32> = gb.iter().map(|p| p.body).collect();
    assert_same(&format!("{what}: bodies"), &body, &b.body);
    // boundary_density: the fluid's density and pressure with the boundary's share, `near`.
    let raw = cpu.raw();
    let state = sim.read_raw(d, q, sph_wgpu::ParticleBuffer::State).unwrap();
    let g_rho: Vec<f32> = state.iter().map(|p| p.density).collect();
    let g_p: Vec<f32> = state.iter().map(|p| p.pressure).collect();
    assert_same(
        &format!("{what}: fluid density"),
        &bits(&g_rho),
        &bits(raw.density),
    );
    assert_same(
        &format!("{what}: fluid pressure"),
        &bits(&g_p),
        &bits(raw.pressure),
    );
    let near: Vec<bool> = sim
        .read_near_boundary(d, q)
        .unwrap()
        .iter()
        .map(|&k| k != 0)
        .collect();
    assert_same(&format!("{what}: near flags"), &near, cpu.near_boundary());
    // boundary_particle_density.
    let rho: Vec<f32> = gb.iter().map(|p| p.density).collect();
    let p: Vec<f32> = gb.iter().map(|p| p.pressure).collect();
    assert_same(
        &format!("{what}: boundary density"),
        &bits(&rho),
        &bits(&b.density),
    );
    assert_same(
        &format!("{what}: boundary pressure"),
        &bits(&p),
        &bits(&b.pressure),
    );
    // forces + boundary_forces: the fluid's accelerations.
    assert_same(
        &format!("{what}: fluid accelerations"),
        &bits3(state.iter().map(|p| p.acc)),
        &bits3(arr(raw.acc)),
    );
    // boundary_reaction, and the bodies' forces summed from it.
    assert_same(
        &format!("{what}: boundary pressure forces"),
        &bits3(gb.iter().map(|p| p.pressure_force)),
        &bits3(arr(&b.pressure_force)),
    );
    assert_same(
        &format!("{what}: boundary friction forces"),
        &bits3(gb.iter().map(|p| p.friction_force)),
        &bits3(arr(&b.friction_force)),
    );
    assert_eq!(
        sim.obstacle_forces(d, q).unwrap(),
        cpu.obstacle_forces(),
        "{what}: forces on the bodies"
    );
}

/// The whole fluid state equal bit for bit.
fn assert_fluid_equal(ctx: &GpuContext, sim: &Simulation, cpu: &CpuSolver, what: &str) {
    let state = sim
        .read_raw(&ctx.device, &ctx.queue, sph_wgpu::ParticleBuffer::State)
        .unwrap();
    let raw = cpu.raw();
    let id: Vec<u32> = state.iter().map(|p| p.id).collect();
    assert_same(&format!("{what}: ids"), &id, raw.id);
    assert_same(
        &format!("{what}: positions"),
        &bits3(state.iter().map(|p| p.pos)),
        &bits3(arr(raw.pos)),
    );
    assert_same(
        &format!("{what}: velocities"),
        &bits3(state.iter().map(|p| p.vel)),
        &bits3(arr(raw.vel_half)),
    );
}

#[test]
fn a_static_obstacle_runs_on_the_gpu_as_on_the_cpu() {
    let scene = pool_around_box(3000);
    static_run_agrees(&scene, false);
}

/// The same pool in a tank three times as large each way: the grid is hashed (its buckets
/// shared by far blocks), and the boundary particles' ranges follow the same mapping.
#[test]
fn a_static_obstacle_on_a_hashed_grid_runs_on_the_gpu_as_on_the_cpu() {
    let mut scene = pool_around_box(3000);
    scene.params.box_max = Vec3::new(6.0, 3.0, 3.0);
    static_run_agrees(&scene, true);
}

/// 40 steps of `scene` on both, every stage's output and the whole state bit for bit.
fn static_run_agrees(scene: &Scene, hashed: bool) {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let scene = scene.clone();
    let mut cpu = CpuSolver::new(&scene).unwrap();
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    assert!(sim.has_obstacles());
    assert_eq!(sim.grid().is_hashed(), hashed);
    assert_eq!(sim.boundary_counts(), cpu.boundary().unwrap().counts());
    // The first evaluation, stage by stage; the terms are at work.
    assert_boundary_state_equal(&ctx, &sim, &cpu, "start");
    let near = cpu.near_boundary().iter().filter(|&&k| k).count();
    assert!(near > 100, "{near} fluid particles near the box");
    // Whole steps: one submission of 10, then steps one by one.
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    sim.step(&mut enc, 10);
    ctx.queue.submit([enc.finish()]);
    cpu.run(10);
    assert_fluid_equal(&ctx, &sim, &cpu, "10 steps");
    assert_boundary_state_equal(&ctx, &sim, &cpu, "10 steps");
    // The pool settles onto the box: its pressure and friction are at work (at the start the
    // fluid is at rest and the pressures are clamped at 0).
    let f = cpu.obstacle_forces()[0];
    assert!(
        f.pressure.length() > 0.1 && f.friction.length() > 0.0,
        "{f:?}"
    );
    for _ in 0..3 {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        sim.step(&mut enc, 10);
        ctx.queue.submit([enc.finish()]);
        cpu.run(10);
    }
    assert_fluid_equal(&ctx, &sim, &cpu, "40 steps");
    assert_boundary_state_equal(&ctx, &sim, &cpu, "40 steps");
    assert_eq!(
        sim.kept_out(&ctx.device, &ctx.queue).unwrap(),
        cpu.kept_out(),
        "keep-out corrections"
    );
}

/// The moving blade's particles are placed on the GPU from f32 poses (the CPU places them in
/// f64), so the runs part by rounding: the first evaluation is bit for bit (both start from
/// the same placement), later steps within the stated tolerances.
#[test]
fn a_moving_obstacle_runs_on_the_gpu_within_rounding_of_the_cpu() {
    let scene = Scene::builtin("stirrer").unwrap().with_particles(3000);
    moving_run_agrees(&scene, 60, false);
}

/// A static post beside the stirrer's blade tip: the blade's particles pass within h of the
/// post's, so Ψ_b is recomputed after every placement (boundary_volume), on both sides.
#[test]
fn a_moving_obstacle_beside_a_static_one_recomputes_the_volumes_as_the_cpu() {
    let mut scene = Scene::builtin("stirrer").unwrap().with_particles(3000);
    let mut post = scene.obstacles[0].clone();
    post.motion = None;
    post.scale = Vec3::new(0.045, 0.2, 0.045);
    post.translate = Vec3::new(0.335, 0.03, 0.18);
    scene.obstacles.push(post);
    moving_run_agrees(&scene, 60, true);
}

/// Runs `scene` `steps` steps on both and holds them to the tolerances of f32 poses;
/// `volumes_change`: some Ψ_b must have changed on the way (bodies passing each other).
fn moving_run_agrees(scene: &Scene, steps: u32, volumes_change: bool) {
    let ctx = gpu();
    let (d, q) = (&ctx.device, &ctx.queue);
    let pipelines = Pipelines::new(d).unwrap();
    let mut cpu = CpuSolver::new(scene).unwrap();
    let mut sim = Simulation::new(d, &pipelines, scene).unwrap();
    assert_boundary_state_equal(&ctx, &sim, &cpu, "start");
    let b0 = cpu.boundary().unwrap();
    let mut psi0: Vec<([u32; 3], f32)> = (0..b0.len())
        .map(|k| (b0.rest[k].to_array().map(f32::to_bits), b0.psi[k]))
        .collect();
    psi0.sort_unstable_by_key(|e| e.0);
    // One step alone (the uniform block's first slot), then the rest in one submission (its
    // slots grown to one per substep).
    for n in [1, steps - 1] {
        let mut enc = d.create_command_encoder(&Default::default());
        sim.step(&mut enc, n);
        q.submit([enc.finish()]);
    }
    cpu.run(steps as u64);
    let b = cpu.boundary().unwrap();
    let gb = sim.read_boundary(d, q).unwrap();
    // The same particles, matched by their rest positions (the order within a cell may differ
    // where rounding moved one across a cell face).
    let mut worst_x = 0.0f32;
    let mut worst_v = 0.0f32;
    let mut worst_psi = 0.0f32;
    let mut psi_changed = 0;
    let mut by_rest: Vec<([u32; 3], usize)> = gb
        .iter()
        .enumerate()
        .map(|(k, p)| (p.rest.map(f32::to_bits), k))
        .collect();
    by_rest.sort_unstable();
    for k in 0..b.len() {
        let key = b.rest[k].to_array().map(f32::to_bits);
        let at = by_rest.binary_search_by(|e| e.0.cmp(&key)).unwrap();
        let g = &gb[by_rest[at].1];
        worst_x = worst_x.max((Vec3A::from(g.pos) - b.pos[k]).length());
        worst_v = worst_v.max((Vec3A::from(g.vel) - b.vel[k]).length());
        worst_psi = worst_psi.max((g.psi / b.psi[k] - 1.0).abs());
        let at = psi0.binary_search_by(|e| e.0.cmp(&key)).unwrap();
        psi_changed += (psi0[at].1 != b.psi[k]) as usize;
    }
    assert_eq!(psi_changed > 0, volumes_change, "{psi_changed} Ψ_b changed");
    println!(
        "{}: boundary within {worst_x} m, {worst_v} m/s, Ψ_b {worst_psi}",
        scene.name
    );
    // The blade turning at 120°/s, up to 0.12 m from its axis (0.25 m/s): a few f32
    // roundings of a 0.3 m position (seen: 3.3e-8 m, 8.1e-8 m/s).
    assert!(worst_x < 2e-7, "boundary positions within {worst_x} m");
    assert!(worst_v < 5e-7, "boundary velocities within {worst_v} m/s");
    assert!(worst_psi < 1e-5, "Ψ_b within {worst_psi} of itself");
    let g = sim.read_particles(d, q).unwrap();
    let c = cpu.snapshot();
    let dx = g
        .pos
        .iter()
        .zip(&c.pos)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0f32, f32::max);
    let dv = g
        .vel
        .iter()
        .zip(&c.vel)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0f32, f32::max);
    let v_max = c.vel.iter().map(|v| v.length()).fold(0.0f32, f32::max);
    println!(
        "{}: fluid within {dx} m, {dv} m/s (v_max {v_max})",
        scene.name
    );
    // Seen: positions equal, velocities within 2.1e-7 m/s, the force within 9e-8 of itself.
    assert!(
        dx < 1e-6,
        "fluid positions within {dx} m after {steps} steps"
    );
    assert!(
        dv < 1e-5 * v_max.max(0.1),
        "fluid velocities within {dv} m/s (v_max {v_max}) after {steps} steps"
    );
    let (fg, fc) = (sim.obstacle_forces(d, q).unwrap(), cpu.obstacle_forces());
    // The blade stirs with a tenth of a newton and more.
    assert!(fc[0].total().length() > 0.01, "{:?}", fc[0]);
    for (fg, fc) in fg.iter().zip(&fc) {
        let err = (fg.total() - fc.total()).length() / fc.total().length().max(0.01);
        println!("{}: force {fg:?} against {fc:?} ({err})", scene.name);
        assert!(err < 1e-5, "force {fg:?} against {fc:?} ({err})");
    }
}

/// Particles pushed into the box at random depths (near the floor too, where the exit is along
/// an axis: the box stands on the floor) are put back out by the GPU keep-out where the CPU
/// twin puts them, within rounding (the closest points come from parry3d on the CPU, from a
/// search over the triangles on the GPU).
#[test]
fn the_gpu_keep_out_puts_particles_where_the_cpu_does() {
    let ctx = gpu();
    let (d, q) = (&ctx.device, &ctx.queue);
    let pipelines = Pipelines::new(d).unwrap();
    let scene = pool_around_box(3000);
    let cpu = CpuSolver::new(&scene).unwrap();
    let sim = Simulation::new(d, &pipelines, &scene).unwrap();
    let mut state = sim.read_raw(d, q, sph_wgpu::ParticleBuffer::State).unwrap();
    let near = cpu.near_boundary().to_vec();
    let geometry = scene.geometry().unwrap();
    let (lo, hi) = geometry.obstacles[0].0.query.bounds();
    let mut rng = Rng(7);
    let mut pushed = 0;
    for (k, p) in state.iter_mut().enumerate() {
        if !near[k] || k % 3 != 0 {
            continue;
        }
        // Inside the box, a third of them within a spacing of the floor.
        let mut x = rng.vec3(lo + 1e-3, hi - 1e-3);
        if pushed % 3 == 0 {
            x.y = rng.range(1e-4, 0.02);
        }
        p.pos = x.to_array();
        p.vel = rng.vec3(Vec3::splat(-1.0), Vec3::splat(1.0)).to_array();
        pushed += 1;
    }
    assert!(pushed > 30, "{pushed} particles pushed in");
    sim.write_raw(q, &state);
    let mut enc = d.create_command_encoder(&Default::default());
    sim.record_boundary_stage(&mut enc, BoundaryStage::KeepOut);
    q.submit([enc.finish()]);
    let out = sim.read_raw(d, q, sph_wgpu::ParticleBuffer::State).unwrap();
    let c = Constants::new(cpu.params(), cpu.derived().mass);
    let mut pos: Vec<Vec3A> = state.iter().map(|p| Vec3A::from(p.pos)).collect();
    let mut vel: Vec<Vec3A> = state.iter().map(|p| Vec3A::from(p.vel)).collect();
    let moved = keep_out(&c, cpu.boundary().unwrap(), &near, &mut pos, &mut vel);
    assert_eq!(moved, pushed, "the CPU moves every pushed particle");
    assert_eq!(
        sim.kept_out(d, q).unwrap(),
        moved as u64,
        "GPU keep-out count"
    );
    let mesh = &geometry.obstacles[0].0.mesh;
    for (k, g) in out.iter().enumerate() {
        let (gx, gv) = (Vec3A::from(g.pos), Vec3A::from(g.vel));
        let dx = (gx - pos[k]).length();
        let dv = (gv - vel[k]).length();
        assert!(
            dx < 1e-6 && dv < 1e-5,
            "slot {k}: GPU {gx:?} {gv:?}, CPU {:?} {:?}",
            pos[k],
            vel[k]
        );
        assert!(
            mesh.winding_number(gx.into()) < 0.5,
            "slot {k} still inside"
        );
    }
}

/// Runs `scene` on the GPU to `end` \[s\], checking every `every` steps that no particle is on
/// the wrong side of a mesh (at its pose then) or outside the box; returns the largest −F_x on
/// obstacle 0 seen and the number of checks. `quiet_until`: the force on every body stays under
/// 1 N before that time.
fn gpu_run_keeps_out(scene: &Scene, end: f64, every: u32, quiet_until: f64) -> (f64, usize) {
    let ctx = gpu();
    let (d, q) = (&ctx.device, &ctx.queue);
    let pipelines = Pipelines::new(d).unwrap();
    let geometry = scene.geometry().unwrap();
    let mut sim = Simulation::new(d, &pipelines, scene).unwrap();
    let p = *sim.params();
    let mut peak = 0.0f64;
    let mut checks = 0;
    while sim.time() < end {
        let mut enc = d.create_command_encoder(&Default::default());
        sim.step(&mut enc, every);
        q.submit([enc.finish()]);
        let t = sim.time();
        let pos = sim.read_positions(d, q).unwrap();
        for (placed, side) in &geometry.obstacles {
            let mesh = match placed.motion {
                Some(m) => {
                    let pose = m.pose(t);
                    let v = placed.mesh.vertices.iter().map(|&v| pose.apply(v));
                    TriMesh::new(v.collect(), placed.mesh.triangles.clone())
                }
                None => placed.mesh.clone(),
            };
            let wrong: Vec<usize> = (0..pos.len())
                .filter(|&i| {
                    let inside = mesh.winding_number(pos[i]) > 0.5;
                    inside == (*side == FluidSide::Outside)
                })
                .collect();
            assert!(
                wrong.is_empty(),
                "{}: t = {t:.3} s: {} particles on the wrong side of {}, e.g. {:?}",
                scene.name,
                wrong.len(),
                placed.label,
                pos[wrong[0]]
            );
        }
        let out = pos
            .iter()
            .filter(|x| !(x.cmpge(p.box_min).all() && x.cmple(p.box_max).all()))
            .count();
        assert_eq!(out, 0, "{}: t = {t:.3} s: outside the box", scene.name);
        let forces = sim.obstacle_forces(d, q).unwrap();
        if t < quiet_until {
            for f in &forces {
                assert!(
                    f.total().length() < 1.0,
                    "t = {t:.3}: {f:?} before the surge"
                );
            }
        }
        peak = peak.max(-forces[0].total().x);
        checks += 1;
    }
    (peak, checks)
}

/// `dam_break_obstacle` at 3000 particles on the GPU through its surge onto the box (0.4 s)
/// and past it: at every check no particle is inside the box or outside the tank, and the
/// force on the box rises from nothing before the surge to a push along −x after it.
#[test]
fn no_particle_enters_the_box_in_a_gpu_dam_break() {
    let scene = Scene::builtin("dam_break_obstacle")
        .unwrap()
        .with_particles(3000);
    let (peak, checks) = gpu_run_keeps_out(&scene, 0.6, 25, 0.3);
    assert!(checks > 10, "{checks} checks");
    assert!(
        peak > 10.0,
        "the surge pushes the box along −x: peak {peak} N"
    );
}

/// The stirrer's turning blade and the wave tank's paddle on the GPU: no particle enters the
/// moving bodies or leaves the box.
#[test]
fn no_particle_enters_a_moving_body_on_the_gpu() {
    for (name, end) in [("stirrer", 0.15), ("wave_tank", 0.3)] {
        let scene = Scene::builtin(name).unwrap().with_particles(2500);
        let (_, checks) = gpu_run_keeps_out(&scene, end, 25, 0.0);
        assert!(checks > 5, "{name}: {checks} checks");
    }
}
