//! The GPU DFSPH passes against their CPU twins on the adapter at hand (lavapipe in CI): the
//! one search (densities, neighbour counts, pairs) and the factors stage by stage, from the
//! GPU's own sorted state; then whole steps of `DfsphSimulation` against
//! `sph_core::reference::DfsphSolver`: the same Δt, iterations and errors every step, and
//! the same particles, bit for bit.

mod common;

use glam::Vec3A;
use sph_core::grid::{CellIndex, Grid};
use sph_core::reference::{self, Constants, DfsphSolver, Pairs};
use sph_core::scene::Scene;
use sph_core::Solver;
use sph_wgpu::dfsph::{DfsphBuffer, DfsphSimulation};
use sph_wgpu::readback::read_buffer;
use sph_wgpu::{DfsphPipelines, ParticleBuffer, Pipelines};

/// The default dam break with a few hundred particles under DFSPH: fast on lavapipe, with
/// walls, corners, a free surface and splashing within the first steps.
fn scene(particles: usize) -> Scene {
    let mut s = Scene::builtin("dam_break")
        .expect("built-in")
        .with_particles(particles);
    s.params.solver = Solver::Dfsph;
    s
}

/// The mirror bits (bit a: axis a mirrored) of a pair word's mirror code a + 3 b + 9 d.
fn mirror_bits(code: u32) -> u32 {
    (0..3).fold(0, |b, a| {
        b | (u32::from(!(code / 3u32.pow(a)).is_multiple_of(3)) << a)
    })
}

/// Where the ghost of the particle at `xj` stands for the particle at `xi` under mirror code
/// a + 3 b + 9 d: per axis, option 0 is no mirror, 1 the first wall within h of x_i (the low
/// one when both are), 2 the second (the pair word's encoding, written out here on its own).
fn ghost_position(c: &Constants, xi: Vec3A, code: u32, xj: Vec3A) -> Vec3A {
    let mut x = xj;
    for axis in 0..3 {
        let option = code / 3u32.pow(axis as u32) % 3;
        let (lo, hi) = (c.box_min[axis], c.box_max[axis]);
        let mut walls = vec![];
        if xi[axis] - lo < c.kernels.h {
            walls.push(lo);
        }
        if hi - xi[axis] < c.kernels.h {
            walls.push(hi);
        }
        if option > 0 {
            x[axis] = -xj[axis] + 2.0 * walls[option as usize - 1];
        }
    }
    x
}

#[test]
fn the_search_and_the_factors_match_their_cpu_twins() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pipelines = Pipelines::new(device).unwrap();
    let dfsph = DfsphPipelines::new(device).unwrap();
    let scene = scene(900);
    let mut sim = DfsphSimulation::new(device, &pipelines, &dfsph, &scene).unwrap();
    // Two steps in, so that velocities, warm starts and the pressure are all set.
    sim.step(device, queue).unwrap();
    sim.step(device, queue).unwrap();
    let inner = sim.simulation();
    let raw = inner
        .read_raw(device, queue, ParticleBuffer::Sorted)
        .unwrap();
    let n = raw.len();
    let pos: Vec<Vec3A> = raw.iter().map(|q| Vec3A::from(q.pos)).collect();
    // The CPU's sort of the GPU's sorted positions is the identity: cell order is kept.
    let params = *sim.params();
    let grid = Grid::new(params.box_min, params.box_max, params.h);
    let mut hashes = Vec::new();
    reference::hash(&grid, &pos, &mut hashes);
    let (mut index, mut counts) = (CellIndex::default(), Vec::new());
    reference::sort(&hashes, grid.num_cells(), &mut index, &mut counts);
    assert!(index.order.iter().enumerate().all(|(k, &o)| k as u32 == o));
    let c = Constants::new(&params, sim.derived().mass);
    let mut pairs = Pairs::default();
    let (mut density, mut neighbours) = (vec![0.0; n], vec![0u32; n]);
    reference::dfsph_pairs(
        &c,
        &grid,
        &index,
        &pos,
        &mut pairs,
        &mut density,
        &mut neighbours,
    );
    let k = sim.pair_capacity() as usize;
    let read_u32 = |b| read_buffer::<u32>(device, queue, sim.buffer(b), 0, n, "test").unwrap();
    let count = read_u32(DfsphBuffer::PairCount);
    let scale: Vec<f32> = read_buffer(
        device,
        queue,
        sim.buffer(DfsphBuffer::PairScale),
        0,
        n * k,
        "test",
    )
    .unwrap();
    let refs: Vec<u32> = read_buffer(
        device,
        queue,
        sim.buffer(DfsphBuffer::PairRef),
        0,
        n * k,
        "test",
    )
    .unwrap();
    let gpu_neighbours = inner
        .read_index(device, queue, sph_wgpu::IndexBuffer::Neighbours)
        .unwrap();
    let mut ghosts = 0;
    for i in 0..n {
        assert_eq!(raw[i].density, density[i], "density of slot {i}");
        assert_eq!(gpu_neighbours[i], neighbours[i], "neighbours of slot {i}");
        let own = pairs.of(i);
        assert_eq!(count[i] as usize, own.len(), "pairs of slot {i}");
        for (m, p) in own.iter().enumerate() {
            let s = m * n + i;
            let (j, code) = (refs[s] & 0x07ff_ffff, refs[s] >> 27);
            assert_eq!(j, p.j, "pair {m} of slot {i}");
            assert_eq!(mirror_bits(code), p.mirror, "pair {m} of slot {i}");
            assert_eq!(
                scale[s],
                -(c.mass * c.kernels.gradient_factor(p.len)),
                "pair {m} of slot {i}"
            );
            // What every pass rebuilds from the pair: m ∇W = s (x_i − x_j), x_j the ghost's.
            let r = pos[i] - ghost_position(&c, pos[i], code, pos[j as usize]);
            assert_eq!(r.length(), p.len, "pair {m} of slot {i}");
            assert_eq!(scale[s] * r, p.grad, "pair {m} of slot {i}");
            ghosts += usize::from(p.mirror != 0);
        }
    }
    assert!(
        ghosts > n,
        "the scene must exercise the mirror ghosts ({ghosts})"
    );
    let mut factor = vec![0.0; n];
    let mut full = vec![0u32; n];
    reference::dfsph_factor(&c, &pairs, &mut factor, &mut full);
    let gpu_factor: Vec<f32> =
        read_buffer(device, queue, sim.buffer(DfsphBuffer::Factor), 0, n, "test").unwrap();
    assert_eq!(gpu_factor, factor);
    assert!(factor.iter().filter(|&&f| f > 0.0).count() > n * 9 / 10);
}

#[test]
fn gpu_dfsph_steps_match_the_cpu_reference_bit_for_bit() {
    const STEPS: usize = 60;
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pipelines = Pipelines::new(device).unwrap();
    let dfsph = DfsphPipelines::new(device).unwrap();
    let mut scene = scene(1200);
    // A tight tolerance, so that the density solve iterates a few times a step.
    scene.params.dfsph.density_tolerance = 2e-6;
    let mut gpu = DfsphSimulation::new(device, &pipelines, &dfsph, &scene).unwrap();
    let mut cpu = DfsphSolver::new(&scene).unwrap();
    gpu.evaluate(device, queue).unwrap();
    assert_eq!(gpu.dt(), cpu.dt(), "the first CFL step");
    // Frames of 5 ms: every few steps one ends on a frame's time.
    let mut end = 0.0;
    for step in 0..STEPS {
        if gpu.time() >= end {
            end += 0.005;
        }
        let g = gpu.step_toward(device, queue, end).unwrap();
        let c = cpu.step_toward(end).unwrap();
        assert_eq!(g, c, "step {step}");
        assert_eq!(gpu.time(), cpu.time(), "time after step {step}");
        if step % 13 == 12 {
            let a = gpu.simulation().read_particles(device, queue).unwrap();
            let b = cpu.snapshot();
            assert_eq!(a.pos, b.pos, "positions after step {step}");
            assert_eq!(a.vel, b.vel, "velocities after step {step}");
            assert_eq!(a.density, b.density, "densities after step {step}");
            assert_eq!(a.pressure, b.pressure, "pressures after step {step}");
            assert_eq!(a.neighbours, b.neighbours, "neighbours after step {step}");
        }
    }
    let (g, c) = (gpu.totals(), cpu.totals());
    assert_eq!(g, c);
    assert!(c.density_iterations >= STEPS as u64 * 4, "{c:?}");
    assert!(gpu.time() > 0.02, "frames of 5 ms were crossed");
    // The device decides when a solve stops: one read-back per solve and one per
    // evaluation, a few more when a solve needs more iterations than the last, far fewer
    // than one per iteration.
    let t = gpu.times();
    let iterations = c.density_iterations + c.divergence_iterations;
    assert!(t.readbacks <= 3 * STEPS as u64 + 1 + 10, "{t:?}");
    assert!(t.readbacks < iterations, "{t:?} vs {c:?}");
}

#[test]
fn pair_slots_too_few_for_a_search_grow_and_the_steps_stay_the_cpus() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pipelines = Pipelines::new(device).unwrap();
    let dfsph = DfsphPipelines::new(device).unwrap();
    let scene = scene(700);
    let mut gpu = DfsphSimulation::new(device, &pipelines, &dfsph, &scene).unwrap();
    // Far fewer slots than a particle's pairs: the first search must grow them.
    gpu.set_pair_capacity(device, queue, 8).unwrap();
    let mut cpu = DfsphSolver::new(&scene).unwrap();
    for step in 0..10 {
        assert_eq!(
            gpu.step(device, queue).unwrap(),
            cpu.step().unwrap(),
            "step {step}"
        );
        if step == 4 {
            // Mid-run too: the search runs again into the smaller slots, and grows them.
            gpu.set_pair_capacity(device, queue, 4).unwrap();
        }
    }
    assert!(gpu.pair_capacity() > 16, "{}", gpu.pair_capacity());
    let a = gpu.simulation().read_particles(device, queue).unwrap();
    let b = cpu.snapshot();
    assert_eq!(a.pos, b.pos);
    assert_eq!(a.vel, b.vel);
}

/// The same steps in a room far larger than the fluid, whose grid is hashed (blocks of 8
/// cells along z in shared buckets; `sparse_grid.rs` covers ranges split at the slabs): the
/// one search of the GPU passes still finds the CPU's pairs in the CPU's order.
#[test]
fn gpu_dfsph_on_a_hashed_grid_matches_the_cpu_reference_bit_for_bit() {
    let ctx = common::gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pipelines = Pipelines::new(device).unwrap();
    let dfsph = DfsphPipelines::new(device).unwrap();
    let mut scene = scene(1200);
    let extent = scene.params.box_max - scene.params.box_min;
    scene.params.box_max = scene.params.box_min + extent * glam::Vec3::new(16.0, 12.0, 40.0);
    let mut gpu = DfsphSimulation::new(device, &pipelines, &dfsph, &scene).unwrap();
    let mut cpu = DfsphSolver::new(&scene).unwrap();
    let grid = *gpu.grid();
    assert!(grid.is_hashed() && grid.slab < grid.dims.z, "{grid:?}");
    assert_eq!(*cpu.grid(), grid);
    gpu.evaluate(device, queue).unwrap();
    for step in 0..30 {
        assert_eq!(
            gpu.step(device, queue).unwrap(),
            cpu.step().unwrap(),
            "step {step}"
        );
    }
    let (a, b) = (
        gpu.simulation().read_particles(device, queue).unwrap(),
        cpu.snapshot(),
    );
    assert_eq!(a.pos, b.pos);
    assert_eq!(a.vel, b.vel);
    assert_eq!(a.neighbours, b.neighbours);
}
