//! The GPU mesher held to the CPU twins of `sph_core::surface` stage by stage: each stage's
//! buffers ([`GpuSurface::read_stages`]) against what its twin makes of the same input, and
//! each later stage fed the GPU's own output of the stage before, so that a divergence is
//! found in the stage that makes it.

mod common;

use common::{gpu, Rng};
use glam::Vec3;
use sph_core::surface::bounds::bounds_words;
use sph_core::surface::cells::{classify, FieldView, POINT_EDGES};
use sph_core::surface::{
    add_brick_ellipsoids, brick_ellipsoid_field, brick_field, brick_keep, ellipsoids,
    fixed_point_scale, marching_cubes, reconstruct, surface_grid, ActiveBricks, Ellipsoid, Mesh,
    NeighbourCells, ScalarField, SurfaceKernel, SurfaceParams,
};
use sph_wgpu::pipelines::WORKGROUP;
use sph_wgpu::surface::{GpuSurface, StageBuffers, SurfacePipelines};
use sph_wgpu::{GpuContext, Pipelines};
use wgpu::util::DeviceExt;

/// A tilted, jittered slab with a lump on one side and drops of several sizes off the other,
/// far from the origin: nothing symmetric for an index mix-up to hide behind.
fn lopsided_fluid(rng: &mut Rng, dx: f32) -> Vec<Vec3> {
    let offset = Vec3::new(-1.2345, 0.4321, 2.2222);
    let jitter = Vec3::splat(0.15 * dx);
    let mut pos = Vec::new();
    for k in 0..6 {
        for j in 0..11 {
            for i in 0..17 {
                let p = Vec3::new(
                    i as f32,
                    j as f32 + 0.3 * i as f32,
                    k as f32 + 0.1 * j as f32,
                );
                pos.push(offset + p * dx + rng.vec3(-jitter, jitter));
            }
        }
    }
    for k in 0..4 {
        for j in 0..5 {
            for i in 0..3 {
                let p = Vec3::new(14.0 + i as f32, 2.0 + j as f32, 6.0 + k as f32);
                pos.push(offset + p * dx + rng.vec3(-jitter, jitter));
            }
        }
    }
    for d in 1..5 {
        let c = offset + Vec3::new(-3.0 * d as f32, 2.0, 9.0 - d as f32) * dx;
        let r = Vec3::splat(0.8 * d as f32 * dx);
        for _ in 0..(6 * d * d) {
            pos.push(c + rng.vec3(-r, r));
        }
    }
    pos
}

/// Meshes `pos` from a GPU buffer (so the bounds stage runs) and reads every stage back.
fn mesh_and_stages(
    ctx: &GpuContext,
    pos: &[Vec3],
    dx: f32,
    params: &SurfaceParams,
) -> (Mesh, StageBuffers) {
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut surf = GpuSurface::new(
        &ctx.device,
        &SurfacePipelines::new(&ctx.device, &pipelines).unwrap(),
    );
    // Packed positions, 12 bytes apart (the simulation's buffer is tested elsewhere).
    let buffer = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("test.stages.positions"),
            contents: bytemuck::cast_slice(pos),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mesh = surf
        .reconstruct_buffer(device, queue, &buffer, 12, pos.len() as u32, dx, params)
        .unwrap();
    let stages = surf.read_stages(&ctx.device, &ctx.queue).unwrap().unwrap();
    (mesh, stages)
}

fn exclusive_scan(v: &[u32]) -> Vec<u32> {
    v.iter()
        .scan(0, |sum, &x| {
            let before = *sum;
            *sum += x;
            Some(before)
        })
        .collect()
}

/// Bounds, active bricks, field, cells and scans: each equal to its twin, bit for bit.
#[test]
fn every_stage_matches_its_cpu_twin() {
    let ctx = gpu();
    let dx = 0.01;
    let pos = lopsided_fluid(&mut Rng(21), dx);
    for params in [
        SurfaceParams::default(),
        SurfaceParams {
            radius: 3.0,
            cell: 0.7,
            iso: 0.4,
            ..SurfaceParams::default()
        },
    ] {
        let what = format!("{params:?}");
        let (mesh, gpu) = mesh_and_stages(&ctx, &pos, dx, &params);
        assert!(mesh.triangle_count() > 1000, "{what}");
        assert_eq!(gpu.bounds, Some(bounds_words(&pos)), "{what}: bounds");

        let grid = surface_grid(&pos, dx, &params).unwrap().unwrap();
        let radius = params.radius * dx;
        let bricks = ActiveBricks::of(&pos, &grid, radius);
        let (active, all) = (bricks.active.len(), bricks.brick_map.len());
        println!("{what}: {active} of {all} bricks active");
        assert!(
            active > 1 && active < all,
            "{what}: {active} of {all} bricks active"
        );
        assert_eq!(gpu.active, bricks.active, "{what}: active list");
        assert_eq!(gpu.brick_map, bricks.brick_map, "{what}: brick map");

        let to_fixed = fixed_point_scale(params.plateau());
        let cpu_field = brick_field(&pos, &grid, radius, &bricks, to_fixed);
        assert!(!cpu_field.overflow);
        let differ = gpu
            .field
            .iter()
            .zip(&cpu_field.values)
            .filter(|(g, c)| g != c)
            .count();
        assert_eq!(differ, 0, "{what}: {differ} field values differ");

        // The cells' twin fed the GPU's field.
        let view = FieldView {
            grid: &grid,
            bricks: &bricks,
            values: &gpu.field,
            from_fixed: 1.0 / to_fixed,
            iso: params.raw_iso(),
        };
        let cells = classify(&view, WORKGROUP);
        assert_eq!(gpu.point_info, cells.point_info, "{what}: point info");
        assert_eq!(gpu.group_vertices, cells.group_vertices, "{what}");
        assert_eq!(gpu.group_triangles, cells.group_triangles, "{what}");
        assert_eq!(gpu.group_vertex_base, exclusive_scan(&cells.group_vertices));
        assert_eq!(
            gpu.group_triangle_base,
            exclusive_scan(&cells.group_triangles)
        );
        let total = |v: &[u32]| v.iter().sum::<u32>() as usize;
        assert_eq!(total(&cells.group_vertices), mesh.positions.len(), "{what}");
        assert_eq!(
            total(&cells.group_triangles),
            mesh.triangle_count(),
            "{what}"
        );
    }
}

/// Emission against `marching_cubes` of the GPU's own field: the same crossed edges, each
/// edge's vertex at the same place, the same triangles between the same edges.
#[test]
fn emission_matches_marching_cubes_of_the_gpu_field() {
    let ctx = gpu();
    let dx = 0.01;
    let pos = lopsided_fluid(&mut Rng(5), dx);
    let params = SurfaceParams::default();
    let (mesh, gpu) = mesh_and_stages(&ctx, &pos, dx, &params);
    let grid = surface_grid(&pos, dx, &params).unwrap().unwrap();
    let bricks = ActiveBricks::of(&pos, &grid, params.radius * dx);
    let from_fixed = 1.0 / fixed_point_scale(params.plateau());
    // The GPU's field on the whole grid, 0 outside the active bricks.
    let mut values = vec![0.0f32; grid.len()];
    for (i, &v) in gpu.field.iter().enumerate() {
        if let Some(g) = bricks.point(i, &grid) {
            values[grid.index(g.x, g.y, g.z)] = v as f32 * from_fixed;
        }
    }
    let cpu = marching_cubes(&ScalarField { grid, values }, params.raw_iso());
    // Each GPU vertex's edge key (3 · point index + axis) from the point's first vertex and
    // its crossed edges; the CPU lists its vertices by ascending key.
    let mut key_of = vec![u64::MAX; mesh.positions.len()];
    for (i, &info) in gpu.point_info.iter().enumerate() {
        let edges = (info >> POINT_EDGES) & 7;
        let Some(g) = bricks.point(i, &grid).filter(|_| edges != 0) else {
            continue;
        };
        let mut v = gpu.vertex_base[i] as usize;
        for axis in 0..3 {
            if edges & (1 << axis) != 0 {
                key_of[v] = grid.index(g.x, g.y, g.z) as u64 * 3 + axis;
                v += 1;
            }
        }
    }
    let mut by_key: Vec<(u64, usize)> = key_of.iter().copied().zip(0..).collect();
    by_key.sort_unstable();
    assert_eq!(cpu.positions.len(), mesh.positions.len());
    let mut cpu_index = vec![0u32; mesh.positions.len()];
    let (mut worst_position, mut worst_normal) = (0.0f32, 1.0f32);
    for (c, &(key, g)) in by_key.iter().enumerate() {
        assert_ne!(key, u64::MAX, "GPU vertex {g} has no edge");
        cpu_index[g] = c as u32;
        worst_position = worst_position.max(mesh.positions[g].distance(cpu.positions[c]));
        worst_normal = worst_normal.min(mesh.normals[g].dot(cpu.normals[c]));
    }
    println!(
        "{} vertices, {} triangles: worst position {:.3e} cells, worst n·n {worst_normal}",
        cpu.positions.len(),
        cpu.triangle_count(),
        worst_position / grid.cell
    );
    assert!(worst_position <= 1e-6 * grid.cell, "{worst_position}");
    assert!(worst_normal > 0.99999, "{worst_normal}");
    // Triangles in CPU numbering, as sets: the same corners in the same winding.
    let canonical = |t: [u32; 3]| {
        let k = (0..3).min_by_key(|&k| t[k]).unwrap();
        [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
    };
    let mut gpu_tris: Vec<[u32; 3]> = mesh
        .indices
        .iter()
        .map(|t| canonical(t.map(|v| cpu_index[v as usize])))
        .collect();
    let mut cpu_tris: Vec<[u32; 3]> = cpu.indices.iter().map(|&t| canonical(t)).collect();
    gpu_tris.sort_unstable();
    cpu_tris.sort_unstable();
    assert!(gpu_tris == cpu_tris, "other triangles");
}

/// The lopsided fluid with what the anisotropic kernel is for: a sheet one particle thick
/// (tilted), a filament and a lone particle.
fn fluid_with_spray(rng: &mut Rng, dx: f32) -> Vec<Vec3> {
    let mut pos = lopsided_fluid(rng, dx);
    let offset = Vec3::new(-1.2345, 0.4321, 2.2222);
    let jitter = Vec3::splat(0.1 * dx);
    for j in 0..7 {
        for i in 0..9 {
            let p = Vec3::new(
                2.0 + i as f32,
                18.0 + 0.2 * i as f32,
                3.0 + j as f32 + 0.5 * i as f32,
            );
            pos.push(offset + p * dx + rng.vec3(-jitter, jitter));
        }
    }
    for i in 0..8 {
        let p = Vec3::new(24.0 + 0.9 * i as f32, 6.0 + 0.4 * i as f32, 2.0);
        pos.push(offset + p * dx + rng.vec3(-jitter, jitter));
    }
    pos.push(offset + Vec3::new(8.0, -7.0, 12.0) * dx);
    pos
}

/// Ellipsoids (f32 bits) that differ.
fn differing(gpu: &[Ellipsoid], cpu: &[Ellipsoid]) -> Vec<usize> {
    assert_eq!(gpu.len(), cpu.len());
    let words = |e: &Ellipsoid| bytemuck::cast::<Ellipsoid, [u32; 16]>(*e);
    (0..gpu.len())
        .filter(|&i| words(&gpu[i]) != words(&cpu[i]))
        .collect()
}

/// The anisotropic kernel stage by stage: neighbour cells, ellipsoids, the field of the
/// ellipsoids, the keep balls and the field with them, each its twin's bit for bit; the
/// cells' twin fed the GPU's field; the mesh closed and within stated bounds of the CPU
/// reference's (f32 field, not fixed point).
#[test]
fn anisotropic_stages_match_their_cpu_twins() {
    let ctx = gpu();
    let dx = 0.01;
    let pos = fluid_with_spray(&mut Rng(33), dx);
    let params = SurfaceParams {
        kernel: SurfaceKernel::Anisotropic,
        ..SurfaceParams::default()
    };
    let (mesh, gpu) = mesh_and_stages(&ctx, &pos, dx, &params);
    let radius = params.radius * dx;
    let a = &params.anisotropy;

    let cells = NeighbourCells::new(&pos, radius);
    assert_eq!(gpu.cell_start, cells.start, "neighbour cell starts");
    assert_eq!(gpu.cell_order, cells.order, "neighbour cell order");

    let cpu_e = ellipsoids(&pos, dx, radius, a);
    let bad = differing(&gpu.ellipsoids, &cpu_e);
    if let Some(&i) = bad.first() {
        panic!(
            "{} of {} ellipsoids differ; particle {i}: GPU {:?}, CPU {:?}",
            bad.len(),
            pos.len(),
            gpu.ellipsoids[i],
            cpu_e[i]
        );
    }
    // Not trivially spheres: stretched, flattened and isolated ones among them.
    let isolated = 1.0 / a.isolated.powi(3);
    let lone = cpu_e.iter().filter(|e| e.amplitude == isolated).count();
    let stretched = cpu_e
        .iter()
        .filter(|e| e.amplitude > 1.3 && e.amplitude < isolated)
        .count();
    println!(
        "{} particles: {lone} isolated, {stretched} flattened",
        pos.len()
    );
    assert!(
        lone >= 1 && stretched > 50,
        "{lone} isolated, {stretched} flattened"
    );

    let grid = surface_grid(&pos, dx, &params).unwrap().unwrap();
    let bricks = ActiveBricks::of(&pos, &grid, params.reach() * dx);
    assert_eq!(gpu.active, bricks.active, "active list");
    assert_eq!(gpu.brick_map, bricks.brick_map, "brick map");

    let to_fixed = params.to_fixed();
    let from_fixed = 1.0 / to_fixed;
    let mut field = brick_ellipsoid_field(&cpu_e, &grid, &bricks, to_fixed);
    let keep = brick_keep(
        &field,
        &grid,
        &bricks,
        from_fixed,
        &cpu_e,
        a.keep * params.raw_iso(),
        a.isolated * radius,
    );
    let bad = differing(&gpu.keep, &keep);
    assert!(
        bad.is_empty(),
        "{} keep balls differ: {:?}",
        bad.len(),
        &bad[..bad.len().min(8)]
    );
    let kept = keep.iter().filter(|e| e.amplitude > 0.0).count();
    println!("{kept} particles kept by a ball");
    assert!(kept >= 1 && kept < pos.len() / 4, "{kept} kept");
    add_brick_ellipsoids(&mut field, &keep, &grid, &bricks, to_fixed);
    assert!(!field.overflow);
    let differ = gpu
        .field
        .iter()
        .zip(&field.values)
        .filter(|(g, c)| g != c)
        .count();
    assert_eq!(differ, 0, "{differ} field values differ");

    let view = FieldView {
        grid: &grid,
        bricks: &bricks,
        values: &gpu.field,
        from_fixed,
        iso: params.raw_iso(),
    };
    let classified = classify(&view, WORKGROUP);
    assert_eq!(gpu.point_info, classified.point_info, "point info");
    assert_eq!(gpu.group_triangles, classified.group_triangles);

    assert!(mesh.is_closed_manifold(), "GPU mesh not closed");
    let cpu = reconstruct(&pos, dx, &params).unwrap();
    assert!(cpu.is_closed_manifold());
    let (gt, ct) = (mesh.triangle_count() as f64, cpu.triangle_count() as f64);
    let (gv, cv) = (mesh.volume(), cpu.volume());
    println!("triangles GPU {gt} CPU {ct}, volume GPU {gv:.6e} CPU {cv:.6e}");
    assert!((gt / ct - 1.0).abs() < 0.005, "triangles {gt} vs {ct}");
    assert!((gv / cv - 1.0).abs() < 0.005, "volume {gv} vs {cv}");
}
