//! The mesher's one-submission path (`sph_wgpu::surface::args`): a frame that fits the
//! sizes kept from the last one is meshed in one submission with one read-back, and gives
//! the staged path's mesh (every stage sized by a read-back) and the windowed path's bit for
//! bit; a frame that outgrows those sizes still meshes right. Submissions and read-backs
//! are counted by the mesher itself ([`SurfaceStats`]).

mod common;

use common::{gpu, Rng};
use glam::Vec3;
use sph_core::scene::Scene;
use sph_core::surface::{Mesh, SurfaceKernel, SurfaceParams};
use sph_wgpu::surface::{GpuSurface, SurfacePipelines, SurfaceStats};
use sph_wgpu::{GpuContext, Pipelines, Simulation};

fn surface(ctx: &GpuContext, pipelines: &Pipelines) -> GpuSurface {
    GpuSurface::new(
        &ctx.device,
        &SurfacePipelines::new(&ctx.device, pipelines).unwrap(),
    )
}

fn step(ctx: &GpuContext, sim: &mut Simulation, substeps: u32) {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    sim.step(&mut enc, substeps);
    ctx.queue.submit([enc.finish()]);
}

/// Asserts `m` is `reference` bit for bit: the same vertices, normals and triangles in the
/// same order.
fn assert_same(m: &Mesh, reference: &Mesh, what: &str) {
    assert_eq!(m.positions.len(), reference.positions.len(), "{what}");
    assert_eq!(m.indices.len(), reference.indices.len(), "{what}");
    let bits = |v: &[Vec3]| -> Vec<[u32; 3]> {
        v.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
    };
    assert!(
        bits(&m.positions) == bits(&reference.positions),
        "{what}: positions"
    );
    assert!(
        bits(&m.normals) == bits(&reference.normals),
        "{what}: normals"
    );
    assert!(m.indices == reference.indices, "{what}: triangles");
}

fn stats(surf: &GpuSurface) -> SurfaceStats {
    surf.last_stats().expect("a mesh")
}

/// A dam-break frame, both kernels: the first frame on a fresh mesher is staged (nothing is
/// known of the sizes), the next frame (20 substeps on) runs in one submission after the
/// bounds' (two submissions, two read-backs; one of each for positions from the CPU, and
/// with the mesh left on the GPU) and gives the staged path's mesh of that frame and the
/// windowed path's, bit for bit.
#[test]
fn one_submission_gives_the_staged_and_windowed_mesh_of_a_dam_break_bit_for_bit() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let scene = Scene::builtin("dam_break").unwrap().with_particles(8000);
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    step(&ctx, &mut sim, 150);
    for kernel in [SurfaceKernel::Isotropic, SurfaceKernel::Anisotropic] {
        let params = SurfaceParams {
            kernel,
            ..SurfaceParams::default()
        };
        let (d, q) = (&ctx.device, &ctx.queue);
        let mut fast = surface(&ctx, &pipelines);
        fast.reconstruct_simulation(d, q, &sim, &params).unwrap();
        let first = stats(&fast);
        assert!(!first.one_submission, "{kernel:?}: {first:?}");
        let aniso = (kernel == SurfaceKernel::Anisotropic) as u32;
        // Bounds, (ellipsoids,) bricks, field and cells, emission.
        assert_eq!(first.submissions, 4 + aniso, "{kernel:?}: {first:?}");
        assert_eq!(first.read_backs, 4, "{kernel:?}: {first:?}");

        step(&ctx, &mut sim, 20);
        let m = fast.reconstruct_simulation(d, q, &sim, &params).unwrap();
        let s = stats(&fast);
        assert!(s.one_submission, "{kernel:?}: {s:?}");
        assert_eq!((s.submissions, s.read_backs), (2, 2), "{kernel:?}: {s:?}");
        // Each pass timed on the GPU (lavapipe has timestamps), read with the status block.
        if ctx
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            let [e, b, f, m] = s.gpu_stage_ms.expect("pass times");
            assert!(b > 0.0 && f > 0.0 && m > 0.0, "{s:?}");
            assert_eq!(e > 0.0, kernel == SurfaceKernel::Anisotropic, "{s:?}");
            assert!(b + f + m + e <= s.stage_ms[3], "{s:?}");
        }
        assert_eq!(first.gpu_stage_ms, None);
        assert!(m.triangle_count() > 2000 && m.is_closed_manifold(), "{s:?}");

        let mut staged = surface(&ctx, &pipelines);
        staged.set_one_submission(false);
        let reference = staged.reconstruct_simulation(d, q, &sim, &params).unwrap();
        let r = stats(&staged);
        assert!(!r.one_submission && r.windows == 1, "{r:?}");
        assert_eq!(
            (s.active_bricks, s.vertices, s.triangles),
            (r.active_bricks, r.vertices, r.triangles)
        );
        assert_same(
            &m,
            &reference,
            &format!("{kernel:?}: one submission vs staged"),
        );

        // Windows of four fifths of the slots (the dam break's bricks are four layers deep,
        // and a window binds the layers beside its own): the same mesh.
        let mut windowed = surface(&ctx, &pipelines);
        windowed.set_binding_limit(Some(2048 * (4 * r.active_bricks as u64).div_ceil(5)));
        let w = windowed
            .reconstruct_simulation(d, q, &sim, &params)
            .unwrap();
        assert!(stats(&windowed).windows > 1, "{:?}", stats(&windowed));
        assert_same(&w, &reference, &format!("{kernel:?}: windowed vs staged"));

        // Left on the GPU: one submission and the status block after the bounds.
        let on_gpu = fast
            .reconstruct_simulation_on_gpu(d, q, &sim, &params)
            .unwrap()
            .unwrap();
        let (nv, nt) = (on_gpu.vertices, on_gpu.triangles);
        let back = on_gpu.read(d, q).unwrap();
        let s = stats(&fast);
        assert!(
            s.one_submission && (s.submissions, s.read_backs) == (2, 2),
            "{s:?}"
        );
        assert_eq!(
            (nv as usize, nt as usize),
            (reference.positions.len(), reference.triangle_count())
        );
        assert_same(&back, &reference, &format!("{kernel:?}: left on the GPU"));

        // Positions from the CPU: no bounds stage, one submission, one read-back.
        let snap = sim.read_particles(d, q).unwrap();
        let spacing = sim.params().spacing;
        let m = fast.reconstruct(d, q, &snap.pos, spacing, &params).unwrap();
        let s = stats(&fast);
        assert!(
            s.one_submission && (s.submissions, s.read_backs) == (1, 1),
            "{s:?}"
        );
        let reference = staged
            .reconstruct(d, q, &snap.pos, spacing, &params)
            .unwrap();
        assert_eq!(stats(&staged).submissions, 3 + aniso);
        assert_same(
            &m,
            &reference,
            &format!("{kernel:?}: positions, one submission vs staged"),
        );
    }
}

/// A block of `nx`·`ny`·`nz` particles `dx` apart from `at`, jittered.
fn block(rng: &mut Rng, at: Vec3, n: [u32; 3], dx: f32) -> Vec<Vec3> {
    let mut pos = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let p = at + Vec3::new(i as f32, j as f32, k as f32) * dx;
                pos.push(p + rng.vec3(Vec3::splat(-0.1 * dx), Vec3::splat(0.1 * dx)));
            }
        }
    }
    pos
}

/// Frames that outgrow the sizes kept from the last one, by their active bricks and by
/// their triangles alone: the attempt in one submission is counted, the frame is meshed
/// again on the staged path, the mesh is the staged path's bit for bit, and the next frame
/// of that size runs in one submission again.
#[test]
fn frames_that_outgrow_the_capacities_still_mesh_right() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let (d, q) = (&ctx.device, &ctx.queue);
    let mut rng = Rng(21);
    let dx = 0.01;
    let params = SurfaceParams::default();
    let small = block(&mut rng, Vec3::ZERO, [6, 5, 4], dx);
    // Far more bricks: a wide block and a drop beside it.
    let mut wide = block(&mut rng, Vec3::ZERO, [40, 22, 12], dx);
    wide.extend(block(&mut rng, Vec3::new(0.5, 0.1, 0.3), [4, 4, 4], dx));
    // The same box as a solid block, then as slabs three particles thick, six apart: as
    // many active bricks or fewer, half as much surface again.
    let solid = block(&mut rng, Vec3::ZERO, [24, 24, 27], dx);
    let slabs: Vec<Vec3> = (0..5)
        .flat_map(|s| {
            block(
                &mut rng,
                Vec3::new(0.0, 0.0, 6.0 * s as f32 * dx),
                [24, 24, 3],
                dx,
            )
        })
        .collect();

    let mut staged = surface(&ctx, &pipelines);
    staged.set_one_submission(false);
    let mut reference = |pos: &[Vec3]| {
        let m = staged.reconstruct(d, q, pos, dx, &params).unwrap();
        (m, stats(&staged))
    };
    let mut surf = surface(&ctx, &pipelines);
    surf.reconstruct(d, q, &small, dx, &params).unwrap();
    let first = stats(&surf);
    assert!(!first.one_submission);

    // Past the slots: the attempt, then bricks, field and cells, emission.
    let m = surf.reconstruct(d, q, &wide, dx, &params).unwrap();
    let s = stats(&surf);
    let (r, rs) = reference(&wide);
    assert!(rs.active_bricks > first.active_bricks * 2, "{rs:?}");
    assert!(
        !s.one_submission && (s.submissions, s.read_backs) == (4, 4),
        "{s:?}"
    );
    assert_same(&m, &r, "past the slot capacity");
    let m = surf.reconstruct(d, q, &wide, dx, &params).unwrap();
    let s = stats(&surf);
    assert!(
        s.one_submission && (s.submissions, s.read_backs) == (1, 1),
        "{s:?}"
    );
    assert_same(&m, &r, "the same frame again, in one submission");

    // Past the triangles alone.
    surf.reconstruct(d, q, &solid, dx, &params).unwrap();
    let (_, solid_stats) = reference(&solid);
    let m = surf.reconstruct(d, q, &slabs, dx, &params).unwrap();
    let s = stats(&surf);
    let (r, rs) = reference(&slabs);
    assert!(
        rs.active_bricks <= solid_stats.active_bricks
            && 4 * rs.triangles > 5 * solid_stats.triangles,
        "{solid_stats:?} then {rs:?}"
    );
    assert!(
        !s.one_submission && (s.submissions, s.read_backs) == (4, 4),
        "{s:?}"
    );
    assert_same(&m, &r, "past the mesh capacity");
    assert!(m.is_closed_manifold());

    // Shrinking is no overflow: the small frame again, in one submission.
    let m = surf.reconstruct(d, q, &small, dx, &params).unwrap();
    let s = stats(&surf);
    assert!(s.one_submission, "{s:?}");
    assert_same(&m, &reference(&small).0, "a smaller frame");
}
