//! A puddle in a room: a box far larger than its fluid hashes its grid's columns
//! (`sph_core::grid::Grid::for_particles`), so memory follows the particles. The GPU keeps the
//! CPU reference's results on the hashed grid, the physics matches the fitted box, and the
//! buffers stay the fitted box's size.

mod common;

use common::{gpu, run};
use glam::Vec3;
use sph_core::reference::{CpuSolver, ParticleSnapshot};
use sph_core::scene::Scene;
use sph_wgpu::{ParticleBuffer, Pipelines, Simulation};

/// Asserts that two runs agree: positions by id within 1e-3 h, the same neighbour counts.
fn assert_agree(a: &ParticleSnapshot, b: &ParticleSnapshot, h: f32, what: &str) {
    let dx = max_dx(a, b);
    assert!(dx <= 1e-3 * h, "{what}: positions differ by {dx} m");
    assert_eq!(a.neighbours, b.neighbours, "{what}: neighbour counts");
}

/// The particle ids in the GPU's storage (sorted) order.
fn sorted_ids(ctx: &sph_wgpu::GpuContext, sim: &Simulation) -> Vec<u32> {
    sim.read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
        .unwrap()
        .iter()
        .map(|q| q.id)
        .collect()
}

/// Largest position difference by particle id [m].
fn max_dx(a: &ParticleSnapshot, b: &ParticleSnapshot) -> f32 {
    a.pos
        .iter()
        .zip(&b.pos)
        .map(|(p, q)| (*p - *q).abs().max_element())
        .fold(0.0, f32::max)
}

#[test]
fn a_puddle_in_a_room_hashes_its_grid_and_keeps_the_fitted_box_results() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let fitted = Scene::builtin("dam_break").unwrap().with_particles(2000);
    // The room reaches far beyond the tank in +x and +y, where the fluid does not get within
    // the steps run, so the walls the fluid feels are the fitted box's. The same particles and
    // the fitted box's Δt (the automatic one follows the box's height).
    let particles = fitted.particles().unwrap();
    let mut cpu_fitted = CpuSolver::from_particles(fitted.params, &particles).unwrap();
    let mut room = fitted.clone();
    let extent = room.params.box_max - room.params.box_min;
    room.params.box_max = room.params.box_min + extent * Vec3::new(24.0, 16.0, 1.0);
    room.params.dt = Some(cpu_fitted.derived().dt);
    let mut cpu_room = CpuSolver::from_particles(room.params, &particles).unwrap();
    let mut sim_room =
        Simulation::from_particles(&ctx.device, &pipelines, room.params, &particles).unwrap();
    let sim_fitted =
        Simulation::from_particles(&ctx.device, &pipelines, fitted.params, &particles).unwrap();
    let (g_room, g_fitted) = (*sim_room.grid(), *sim_fitted.grid());
    assert!(!g_fitted.is_hashed(), "{g_fitted:?}");
    assert!(g_room.is_hashed(), "{g_room:?}");
    assert_eq!(*cpu_room.grid(), g_room);
    assert!(
        g_room.dense_cells() > 100 * g_fitted.dense_cells(),
        "{} against {} cells",
        g_room.dense_cells(),
        g_fitted.dense_cells()
    );
    // Memory follows the particles: at a size past the smallest hashed grid, the room's
    // buffers are the fitted box's within the bucket rounding, not 384 times them.
    let big = |scene: &Scene| {
        let scene = scene.clone().with_particles(200_000);
        let sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
        (
            sim.gpu_bytes() as f64 / sim.len() as f64,
            sim.grid().dense_cells(),
        )
    };
    let ((room_bytes, room_cells), (fitted_bytes, fitted_cells)) = (big(&room), big(&fitted));
    assert!(
        room_cells > 300 * fitted_cells,
        "{room_cells} against {fitted_cells} cells"
    );
    assert!(
        room_bytes <= 1.1 * fitted_bytes && room_bytes <= 160.0,
        "{room_bytes} bytes a particle in the room against {fitted_bytes} in the fitted box"
    );

    let h = room.params.h;
    for block in 1..=4 {
        run(&ctx, |enc| sim_room.step(enc, 100));
        cpu_room.run(100);
        cpu_fitted.run(100);
        let g = sim_room.read_particles(&ctx.device, &ctx.queue).unwrap();
        let (c, f) = (cpu_room.snapshot(), cpu_fitted.snapshot());
        // The GPU on the hashed grid: the CPU reference's sums in the CPU's order (bitwise on
        // lavapipe's Vulkan; the tolerance is the other adapters' of `runs.rs`).
        assert_agree(&g, &c, h, &format!("step {}, GPU and CPU", 100 * block));
        // The hashed grid against the fitted one: the same neighbours summed in another order,
        // so only rounding apart.
        assert_agree(
            &c,
            &f,
            h,
            &format!("step {}, room and fitted box", 100 * block),
        );
    }
    let moved = cpu_room
        .snapshot()
        .pos
        .iter()
        .zip(&particles)
        .map(|(p, q)| (*p - q.pos).length())
        .fold(0.0, f32::max);
    assert!(moved > 0.5 * h, "the fluid moved only {moved} m");
    let ids = sorted_ids(&ctx, &sim_room);
    assert_eq!(ids, cpu_room.raw().id, "sorted order on the hashed grid");
}

/// A pool spreading over the floor of a room much larger than it in every direction: the
/// hashed grid's z-ranges cross slabs, blocks share buckets, and the GPU keeps the CPU
/// reference's results and order.
#[test]
fn a_pool_spreading_in_a_hashed_room_runs_as_on_the_cpu() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut scene = Scene::builtin("drop").unwrap().with_particles(2000);
    let particles = scene.particles().unwrap();
    let dt = CpuSolver::from_particles(scene.params, &particles)
        .unwrap()
        .derived()
        .dt;
    let extent = scene.params.box_max - scene.params.box_min;
    scene.params.box_max = scene.params.box_min + extent * Vec3::new(12.0, 6.0, 12.0);
    scene.params.dt = Some(dt);
    let mut cpu = CpuSolver::from_particles(scene.params, &particles).unwrap();
    let mut sim =
        Simulation::from_particles(&ctx.device, &pipelines, scene.params, &particles).unwrap();
    let grid = *sim.grid();
    assert!(grid.is_hashed() && grid.slab < grid.dims.z, "{grid:?}");
    let h = scene.params.h;
    for block in 1..=3 {
        run(&ctx, |enc| sim.step(enc, 100));
        cpu.run(100);
        let (g, c) = (
            sim.read_particles(&ctx.device, &ctx.queue).unwrap(),
            cpu.snapshot(),
        );
        assert_agree(&g, &c, h, &format!("step {}, GPU and CPU", 100 * block));
    }
    // The fluid fills z-cells on both sides of a slab boundary, so the parts were exercised.
    let z_cells: std::collections::BTreeSet<u32> = cpu
        .snapshot()
        .pos
        .iter()
        .map(|p| grid.cell_of(*p).z)
        .collect();
    assert!(
        z_cells.iter().any(|z| z % grid.slab == 0 && *z > 0),
        "{z_cells:?} (slab {})",
        grid.slab
    );
    let ids = sorted_ids(&ctx, &sim);
    assert_eq!(ids, cpu.raw().id, "sorted order on the hashed grid");
}
