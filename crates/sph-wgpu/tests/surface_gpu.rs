//! The GPU surface (`sph_wgpu::surface`) against the CPU reference (`sph_core::surface`) and
//! the checks of VALIDATION.md, "Surface meshes", on the GPU.

mod common;

use common::{gpu, Rng};
use glam::Vec3;
use sph_core::scene::Scene;
use sph_core::surface::samples::ambiguous_xy_faces;
use sph_core::surface::{
    metaball_field, reconstruct, surface_grid, AnisotropyParams, Mesh, SurfaceKernel, SurfaceParams,
};
use sph_wgpu::surface::{GpuSurface, GpuSurfaceError, SurfacePipelines};
use sph_wgpu::{GpuContext, GpuError, GpuParticle, Pipelines, Simulation};
use std::collections::HashMap;
use wgpu::util::DeviceExt;

fn surface(ctx: &GpuContext) -> GpuSurface {
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    GpuSurface::new(
        &ctx.device,
        &SurfacePipelines::new(&ctx.device, &pipelines).unwrap(),
    )
}

/// How far apart two meshes of the same particles are.
#[derive(Debug)]
struct Agreement {
    cpu_vertices: usize,
    gpu_vertices: usize,
    cpu_triangles: usize,
    gpu_triangles: usize,
    volume_error: f64,
    /// Largest distance from a GPU vertex to the nearest CPU vertex, in cells.
    worst_distance: f32,
    /// Smallest dot product of the normals of matched vertices.
    worst_normal: f32,
    /// GPU vertices with no CPU vertex within 1e-3 cells.
    unmatched: usize,
}

fn compare(cpu: &Mesh, gpu: &Mesh, cell: f32) -> Agreement {
    // CPU vertices bucketed by position at half a cell, searched in the 27 buckets around.
    let key = |p: Vec3| (p / (0.5 * cell)).floor().as_ivec3();
    let mut buckets: HashMap<glam::IVec3, Vec<usize>> = HashMap::new();
    for (i, p) in cpu.positions.iter().enumerate() {
        buckets.entry(key(*p)).or_default().push(i);
    }
    let (mut worst_distance, mut worst_normal, mut unmatched) = (0.0f32, 1.0f32, 0);
    for (p, n) in gpu.positions.iter().zip(&gpu.normals) {
        let k = key(*p);
        let mut best: Option<(f32, usize)> = None;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    for &i in buckets
                        .get(&(k + glam::IVec3::new(dx, dy, dz)))
                        .into_iter()
                        .flatten()
                    {
                        let d = cpu.positions[i].distance(*p);
                        if best.is_none_or(|b| d < b.0) {
                            best = Some((d, i));
                        }
                    }
                }
            }
        }
        match best {
            Some((d, i)) if d < 1e-3 * cell => {
                worst_distance = worst_distance.max(d / cell);
                worst_normal = worst_normal.min(n.dot(cpu.normals[i]));
            }
            _ => unmatched += 1,
        }
    }
    Agreement {
        cpu_vertices: cpu.positions.len(),
        gpu_vertices: gpu.positions.len(),
        cpu_triangles: cpu.triangle_count(),
        gpu_triangles: gpu.triangle_count(),
        volume_error: gpu.volume() / cpu.volume() - 1.0,
        worst_distance,
        worst_normal,
        unmatched,
    }
}

/// Counts may differ only where a field value lies within rounding of the iso value: a few
/// vertices in a hundred thousand.
fn assert_agree(a: &Agreement, what: &str) {
    println!("{what}: {a:?}");
    let tol = |n: usize| 4 + n / 20_000;
    assert!(
        a.cpu_vertices.abs_diff(a.gpu_vertices) <= tol(a.cpu_vertices),
        "{what}: vertex counts {a:?}"
    );
    assert!(
        a.cpu_triangles.abs_diff(a.gpu_triangles) <= tol(a.cpu_triangles),
        "{what}: triangle counts {a:?}"
    );
    assert!(a.unmatched <= tol(a.cpu_vertices), "{what}: {a:?}");
    assert!(a.volume_error.abs() < 0.005, "{what}: {a:?}");
    assert!(a.worst_distance < 1e-3, "{what}: {a:?}");
    assert!(a.worst_normal > 0.999, "{what}: {a:?}");
}

fn assert_closed(m: &Mesh, what: &str) {
    if let Err(e) = m.check_closed_manifold() {
        panic!("{what}: {e}");
    }
    assert!(m.volume() > 0.0, "{what}: signed volume {}", m.volume());
}

/// A closed mesh whose every triangle is wound with its vertex normals (outward, since the
/// normals are −∇f). Thin necks and sharp corners break this on the CPU too, so it is
/// asserted for smooth shapes only.
fn assert_closed_outward(m: &Mesh, what: &str) {
    assert_closed(m, what);
    let against = m
        .indices
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n: Vec3 = t.iter().map(|&i| m.normals[i as usize]).sum();
            (b - a).cross(c - a).dot(n) <= 0.0
        })
        .count();
    assert_eq!(against, 0, "{what}: triangles wound against their normals");
}

/// A jittered lattice block with a few drops beside it (some too small to show).
fn block_and_drops(rng: &mut Rng, dx: f32, n: u32) -> Vec<Vec3> {
    let mut pos = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n + 7 {
                let p = Vec3::new(i as f32, j as f32, k as f32) * dx;
                pos.push(p + rng.vec3(Vec3::splat(-0.1 * dx), Vec3::splat(0.1 * dx)));
            }
        }
    }
    for d in 0..6 {
        let c = Vec3::new(0.5 + 0.3 * d as f32, 1.6, 0.4) * (n as f32 * dx);
        let r = (1.0 + d as f32) * dx;
        for _ in 0..(8 * (d + 1) * (d + 1)) {
            pos.push(c + rng.vec3(Vec3::splat(-r), Vec3::splat(r)));
        }
    }
    pos
}

#[test]
fn gpu_mesh_matches_the_cpu_reference() {
    let ctx = gpu();
    let mut surf = surface(&ctx);
    let mut rng = Rng(7);
    let dx = 0.01;
    // Off the origin, so the grid's origin is not 0.
    let pos: Vec<Vec3> = block_and_drops(&mut rng, dx, 14)
        .into_iter()
        .map(|p| p + Vec3::new(-0.3131, 0.2718, 1.4321))
        .collect();
    for params in [
        SurfaceParams::default(),
        SurfaceParams {
            radius: 2.0,
            cell: 1.0,
            iso: 0.6,
            ..SurfaceParams::default()
        },
        SurfaceParams {
            radius: 3.0,
            cell: 0.3,
            iso: 0.45,
            ..SurfaceParams::default()
        },
        SurfaceParams {
            kernel: SurfaceKernel::Anisotropic,
            ..SurfaceParams::default()
        },
        SurfaceParams {
            radius: 3.0,
            cell: 0.4,
            iso: 0.55,
            kernel: SurfaceKernel::Anisotropic,
            anisotropy: AnisotropyParams {
                smoothing: 0.5,
                keep: 2.5,
                max_ratio: 6.0,
                ..AnisotropyParams::default()
            },
        },
    ] {
        let what = format!("{params:?}");
        let cpu = reconstruct(&pos, dx, &params).unwrap();
        let g = surf
            .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
            .unwrap();
        assert!(cpu.triangle_count() > 1000, "{what}");
        assert_agree(&compare(&cpu, &g, params.cell * dx), &what);
        assert_closed(&g, &what);
        assert_eq!(
            g.euler_characteristic(),
            cpu.euler_characteristic(),
            "{what}"
        );
        let stats = surf.last_stats().unwrap();
        assert_eq!(
            Some(stats.grid),
            surface_grid(&pos, dx, &params).unwrap(),
            "{what}"
        );
        assert!(stats.active_bricks < stats.bricks, "{what}: {stats:?}");
        assert_eq!(stats.vertices as usize, g.positions.len());
        // Integer sums: the same mesh, bit for bit, on a second run and from the particles
        // in another order.
        let again = surf
            .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
            .unwrap();
        assert!(again == g, "{what}: a second run differs");
        if params.kernel == SurfaceKernel::Anisotropic {
            // Its neighbour sums run in the particles' order, on the CPU too.
            continue;
        }
        let reversed: Vec<Vec3> = pos.iter().rev().copied().collect();
        let shuffled = surf
            .reconstruct(&ctx.device, &ctx.queue, &reversed, dx, &params)
            .unwrap();
        assert!(shuffled == g, "{what}: the particle order changes the mesh");
    }
}

#[test]
fn one_metaball_on_the_gpu_is_a_closed_outward_sphere() {
    let ctx = gpu();
    let mut surf = surface(&ctx);
    let dx = 0.01;
    let center = Vec3::new(0.3137, -0.2718, 0.1414);
    for cells_per_radius in [4u32, 8, 16] {
        // Raw iso ½ (the CPU test's sphere of radius R/2) is iso ½/P of the normalised field.
        let base = SurfaceParams::default();
        let params = SurfaceParams {
            cell: base.radius / (2 * cells_per_radius) as f32,
            iso: 0.5 / base.plateau(),
            ..base
        };
        let what = format!("{cells_per_radius} cells per radius");
        let m = surf
            .reconstruct(&ctx.device, &ctx.queue, &[center], dx, &params)
            .unwrap();
        let cpu = reconstruct(&[center], dx, &params).unwrap();
        assert_agree(&compare(&cpu, &m, params.cell * dx), &what);
        assert_closed_outward(&m, &what);
        assert_eq!(m.euler_characteristic(), 2, "{what}");
        let r = 0.5 * (base.radius * dx) as f64;
        let err = m.volume() / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3)) - 1.0;
        let worst = m
            .positions
            .iter()
            .zip(&m.normals)
            .map(|(p, n)| n.dot((*p - center).normalize()))
            .fold(1.0f32, f32::min);
        println!(
            "{what}: {} triangles, volume {:+.3}%, worst n·r̂ {worst:.5}",
            m.triangle_count(),
            100.0 * err
        );
        // VALIDATION.md: −3.7% at 4, −0.9% at 8, −0.2% at 16 cells per radius.
        let (lo, hi) = match cells_per_radius {
            4 => (-0.05, -0.025),
            8 => (-0.012, -0.006),
            _ => (-0.004, -0.001),
        };
        assert!((lo..hi).contains(&err), "{what}: volume error {err}");
        assert!(worst > 0.99, "{what}: n·r̂ {worst}");
    }
}

#[test]
fn saddle_rich_random_clouds_stay_closed_and_manifold_on_the_gpu() {
    let ctx = gpu();
    let mut surf = surface(&ctx);
    for seed in 1..=3u64 {
        let mut rng = Rng(100 + seed);
        let dx = 0.01;
        let pos: Vec<Vec3> = (0..2500)
            .map(|_| rng.vec3(Vec3::ZERO, Vec3::new(0.25, 0.18, 0.2)))
            .collect();
        for iso in [0.15, 0.25, 0.35] {
            let params = SurfaceParams {
                radius: 2.0,
                cell: 1.0,
                iso,
                ..SurfaceParams::default()
            };
            let what = format!("seed {seed} iso {iso}");
            let grid = surface_grid(&pos, dx, &params).unwrap().unwrap();
            let field = metaball_field(&pos, &grid, params.radius * dx);
            let saddles = ambiguous_xy_faces(&field, params.raw_iso());
            assert!(saddles > 30, "{what}: {saddles} ambiguous faces");
            let m = surf
                .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
                .unwrap();
            assert_closed(&m, &what);
            assert!(m.triangle_count() > 2000, "{what}");
            let cpu = reconstruct(&pos, dx, &params).unwrap();
            assert_eq!(
                m.euler_characteristic(),
                cpu.euler_characteristic(),
                "{what}"
            );
            assert_agree(&compare(&cpu, &m, params.cell * dx), &what);
        }
    }
}

#[test]
fn simulation_buffer_meshes_like_its_read_back_particles() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut surf = GpuSurface::new(
        &ctx.device,
        &SurfacePipelines::new(&ctx.device, &pipelines).unwrap(),
    );
    let scene = Scene::builtin("dam_break").unwrap().with_particles(6000);
    let mut sim = Simulation::new(&ctx.device, &pipelines, &scene).unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    sim.step(&mut enc, 200);
    ctx.queue.submit([enc.finish()]);
    let params = SurfaceParams::default();
    let g = surf
        .reconstruct_simulation(&ctx.device, &ctx.queue, &sim, &params)
        .unwrap();
    let snap = sim.read_particles(&ctx.device, &ctx.queue).unwrap();
    let spacing = sim.params().spacing;
    assert_eq!(
        Some(surf.last_stats().unwrap().grid),
        surface_grid(&snap.pos, spacing, &params).unwrap(),
        "the box reduced on the GPU gives the CPU's grid"
    );
    // Left on the GPU, the same mesh: its buffers hold what the read-back gave.
    let on_gpu = surf
        .reconstruct_simulation_on_gpu(&ctx.device, &ctx.queue, &sim, &params)
        .unwrap()
        .unwrap();
    assert_eq!(on_gpu.vertices as usize, g.positions.len());
    assert_eq!(on_gpu.triangles as usize, g.triangle_count());
    let back = on_gpu.read(&ctx.device, &ctx.queue).unwrap();
    assert!(
        back == g,
        "the mesh left on the GPU differs from the read-back one"
    );
    let cpu = reconstruct(&snap.pos, spacing, &params).unwrap();
    assert_closed(&g, "dam break");
    assert_agree(&compare(&cpu, &g, params.cell * spacing), "dam break");
    // About the fluid's volume N·m/ρ0: a small block (6000 particles, 19 across) loses less
    // to the rounding of its edges than it gains from the jittered lattice (+5.3% here).
    let fluid = snap.pos.len() as f64 * (sim.derived().mass / sim.params().rest_density) as f64;
    assert!(
        (g.volume() / fluid - 1.0).abs() < 0.1,
        "{} vs {fluid}",
        g.volume()
    );
    // The anisotropic kernel from the simulation's buffer (48-byte particles, in cell
    // order): the CPU's mesh of the read-back particles (in id order, so its neighbour sums
    // round otherwise) within the stated bounds, every particle inside.
    let aniso = SurfaceParams {
        kernel: SurfaceKernel::Anisotropic,
        ..params
    };
    let g = surf
        .reconstruct_simulation(&ctx.device, &ctx.queue, &sim, &aniso)
        .unwrap();
    let cpu = reconstruct(&snap.pos, spacing, &aniso).unwrap();
    assert_closed(&g, "dam break, anisotropic");
    let (gt, ct) = (g.triangle_count() as f64, cpu.triangle_count() as f64);
    assert!((gt / ct - 1.0).abs() < 0.005, "{gt} vs {ct} triangles");
    assert!((g.volume() / cpu.volume() - 1.0).abs() < 0.005);
    let inside = sph_core::surface::enclosure(&g, &snap.pos, 0.5 * spacing);
    assert_eq!(inside.outside, 0, "{inside:?}");
}

#[test]
fn bad_input_gives_clear_errors() {
    let ctx = gpu();
    let mut surf = surface(&ctx);
    let params = SurfaceParams::default();
    let (dev, q) = (&ctx.device, &ctx.queue);
    let mut pos: Vec<Vec3> = (0..500)
        .map(|i| Vec3::new(i as f32 * 0.01, 0.0, 0.0))
        .collect();
    // The CPU reference's checks, through the same error.
    let bad = SurfaceParams { iso: 1.5, ..params };
    let e = surf.reconstruct(dev, q, &pos, 0.01, &bad).unwrap_err();
    assert!(e.to_string().contains("`iso` = 1.5"), "{e}");
    assert!(surf
        .reconstruct(dev, q, &[], 0.01, &params)
        .unwrap()
        .is_empty());
    // A NaN in a GPU buffer is found by the bounds pass.
    pos[123].y = f32::NAN;
    pos[321].z = f32::INFINITY;
    let particles: Vec<GpuParticle> = pos
        .iter()
        .enumerate()
        .map(|(i, p)| GpuParticle::new(*p, Vec3::ZERO, i as u32))
        .collect();
    let buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("test.particles"),
        contents: bytemuck::cast_slice(&particles),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let e = surf
        .reconstruct_buffer(dev, q, &buf, 48, 500, 0.01, &params)
        .unwrap_err();
    assert!(
        matches!(
            e,
            GpuSurfaceError::NonFiniteParticles {
                count: 2,
                first: 123
            }
        ),
        "{e}"
    );
    let e = surf
        .reconstruct_buffer(dev, q, &buf, 48, 501, 0.01, &params)
        .unwrap_err();
    assert!(e.to_string().contains("the buffer has 24000"), "{e}");
    // Particles 100 times closer than the spacing given overflow the fixed-point field.
    let heap: Vec<Vec3> = (0..20_000).map(|i| Vec3::splat(i as f32 * 1e-7)).collect();
    let e = surf.reconstruct(dev, q, &heap, 0.01, &params).unwrap_err();
    assert!(matches!(e, GpuSurfaceError::FieldOverflow { .. }), "{e}");
    assert!(e.to_string().contains("real spacing"), "{e}");
}

/// A device of `ctx`'s adapter that allows storage bindings of `bytes` only.
fn device_with_binding_limit(ctx: &GpuContext, bytes: u64) -> (wgpu::Device, wgpu::Queue) {
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: bytes,
        ..ctx.adapter.limits()
    };
    pollster::block_on(ctx.adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("test.small"),
        required_limits: limits,
        ..Default::default()
    }))
    .unwrap()
}

#[test]
fn windows_past_the_binding_limit_give_the_same_mesh_bit_for_bit() {
    let ctx = gpu();
    let mut rng = Rng(3);
    // Windows are runs of brick z-layers, each with a layer of neighbours on either side:
    // a tall column (with drops beside it) leaves room for several.
    let dx = 0.01;
    let mut pos: Vec<Vec3> = block_and_drops(&mut rng, dx, 9)
        .into_iter()
        .map(|p| Vec3::new(p.x, p.z, p.y))
        .collect();
    for k in 0..90 {
        for j in 0..7 {
            for i in 0..8 {
                let p = Vec3::new(i as f32, j as f32, k as f32 + 9.0) * dx;
                pos.push(p + rng.vec3(Vec3::splat(-0.1 * dx), Vec3::splat(0.1 * dx)));
            }
        }
    }
    let params = SurfaceParams::default();
    let mut surf = surface(&ctx);
    let whole = surf
        .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
        .unwrap();
    let stats = surf.last_stats().unwrap();
    assert_eq!(stats.windows, 1);
    assert!(whole.triangle_count() > 10_000 && whole.is_closed_manifold());
    let slots = stats.active_bricks as u64;
    assert_eq!(stats.mesh_windows, 1);
    let mesh_bytes = 12 * stats.vertices.max(stats.triangles) as u64;
    // Limits that leave room for about a half, a third and a fifth of the slots per window
    // (from a third on, less than the mesh's arrays, but each window's share of them fits):
    // the same vertices, normals and triangles in the same order, every time.
    for parts in [2u64, 3, 5] {
        let limit = 2048 * slots.div_ceil(parts);
        surf.set_binding_limit(Some(limit));
        let m = surf
            .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
            .unwrap();
        let s = surf.last_stats().unwrap();
        assert!(s.windows as u64 > parts, "1/{parts}: {} windows", s.windows);
        assert!(
            s.mesh_windows >= s.windows && s.mesh_windows as u64 >= mesh_bytes.div_ceil(limit),
            "1/{parts}: {s:?}"
        );
        assert!(m == whole, "{} windows: a different mesh", s.windows);
    }
    // A device whose own limit is small windows the same way.
    let limit = 2048 * slots.div_ceil(3);
    assert!(limit < mesh_bytes);
    let (device, queue) = device_with_binding_limit(&ctx, limit.next_multiple_of(256));
    let pipelines = Pipelines::new(&device).unwrap();
    let mut small = GpuSurface::new(
        &device,
        &SurfacePipelines::new(&device, &pipelines).unwrap(),
    );
    let m = small
        .reconstruct(&device, &queue, &pos, dx, &params)
        .unwrap();
    let s = small.last_stats().unwrap();
    assert!(s.windows > 1, "{s:?}");
    assert!(
        m == whole,
        "a different mesh on the device of {limit} bytes"
    );
}

/// The anisotropic kernel's keep step reads the field at each particle in the window that
/// owns the particle's cell, across the windows' seams: the same mesh in every windowing.
#[test]
fn anisotropic_windows_give_the_same_mesh_bit_for_bit() {
    let ctx = gpu();
    let mut rng = Rng(8);
    let dx = 0.01;
    // A tall column (room for several windows of brick z-layers) and beside it a column of
    // loose spray (1.6 spacings apart) through every window.
    let mut pos: Vec<Vec3> = block_and_drops(&mut rng, dx, 7);
    for k in 0..80 {
        for j in 0..6 {
            for i in 0..7 {
                let p = Vec3::new(i as f32, j as f32, k as f32 + 9.0) * dx;
                pos.push(p + rng.vec3(Vec3::splat(-0.1 * dx), Vec3::splat(0.1 * dx)));
            }
        }
    }
    for k in 0..55 {
        let p = Vec3::new(12.0 + 0.3 * (k % 3) as f32, 2.0, 1.6 * k as f32) * dx;
        pos.push(p + rng.vec3(Vec3::splat(-0.2 * dx), Vec3::splat(0.2 * dx)));
    }
    let params = SurfaceParams {
        kernel: SurfaceKernel::Anisotropic,
        ..SurfaceParams::default()
    };
    let mut surf = surface(&ctx);
    let whole = surf
        .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
        .unwrap();
    let stats = surf.last_stats().unwrap();
    assert_eq!(stats.windows, 1);
    assert!(stats.anisotropy_ms > 0.0);
    assert!(whole.is_closed_manifold());
    let inside = sph_core::surface::enclosure(&whole, &pos, 0.5 * dx);
    assert_eq!(inside.outside, 0, "{inside:?}");
    for parts in [2u64, 3] {
        surf.set_binding_limit(Some(2048 * (stats.active_bricks as u64).div_ceil(parts)));
        let m = surf
            .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
            .unwrap();
        let s = surf.last_stats().unwrap();
        assert!(s.windows as u64 > parts, "1/{parts}: {} windows", s.windows);
        assert!(m == whole, "{} windows: a different mesh", s.windows);
    }
}

/// What the anisotropic kernel is for, on the GPU: a lone particle and a sheet one particle
/// thick, which the isotropic kernel loses, give closed meshes around every particle.
#[test]
fn anisotropic_kernel_keeps_a_lone_particle_and_a_sheet_on_the_gpu() {
    let ctx = gpu();
    let mut surf = surface(&ctx);
    let dx = 0.01;
    let mut rng = Rng(4);
    let mut pos = vec![Vec3::new(0.3, -0.2, 0.11)];
    for j in 0..12 {
        for i in 0..15 {
            let p = Vec3::new(i as f32, 0.3 * j as f32, j as f32) * dx;
            pos.push(p + rng.vec3(Vec3::splat(-0.05 * dx), Vec3::splat(0.05 * dx)));
        }
    }
    let aniso = SurfaceParams {
        kernel: SurfaceKernel::Anisotropic,
        ..SurfaceParams::default()
    };
    let iso = SurfaceParams::default();
    let (dev, q) = (&ctx.device, &ctx.queue);
    let lost = surf.reconstruct(dev, q, &pos, dx, &iso).unwrap();
    assert!(
        lost.is_empty(),
        "isotropic: {} triangles",
        lost.triangle_count()
    );
    let m = surf.reconstruct(dev, q, &pos, dx, &aniso).unwrap();
    assert_closed(&m, "anisotropic");
    let inside = sph_core::surface::enclosure(&m, &pos, 0.5 * dx);
    assert_eq!(inside.outside, 0, "{inside:?}");
    // Two bodies: the droplet and the sheet.
    assert_eq!(m.euler_characteristic(), 4);
}

#[test]
fn sizes_past_the_device_limits_are_refused_with_the_limit_named() {
    let ctx = gpu();
    // Bindings of 128 KiB: 64 bricks' points, fewer than one brick and its neighbours (a
    // layer of 120 bricks on either side).
    let (device, queue) = device_with_binding_limit(&ctx, 128 << 10);
    let pipelines = Pipelines::new(&device).unwrap();
    let mut surf = GpuSurface::new(
        &device,
        &SurfacePipelines::new(&device, &pipelines).unwrap(),
    );
    let mut rng = Rng(3);
    let pos = block_and_drops(&mut rng, 0.01, 16);
    let e = surf
        .reconstruct(&device, &queue, &pos, 0.01, &SurfaceParams::default())
        .unwrap_err();
    let GpuSurfaceError::Gpu(GpuError::TooLarge { limit_name, .. }) = &e else {
        panic!("{e}")
    };
    assert_eq!(*limit_name, "max_storage_buffer_binding_size");
    assert!(e.to_string().contains("neighbours"), "{e}");
    // The same surface still meshes what fits: a corner of the block.
    let small: Vec<Vec3> = pos
        .iter()
        .filter(|p| p.max_element() < 0.045)
        .copied()
        .collect();
    let m = surf
        .reconstruct(&device, &queue, &small, 0.01, &SurfaceParams::default())
        .unwrap();
    assert!(m.is_closed_manifold() && m.triangle_count() > 0);
}

#[test]
fn thin_sheets_past_the_limit_emit_in_mesh_windows_bit_for_bit() {
    let ctx = gpu();
    let mut rng = Rng(11);
    // Slabs three particles thick, close together: more triangles per brick than the field
    // has points, so the mesh's own arrays pass a limit that the per-point arrays keep to.
    let dx = 0.01;
    let mut pos = Vec::new();
    for slab in 0..12 {
        for k in 0..3 {
            for j in 0..16 {
                for i in 0..16 {
                    let p = Vec3::new(i as f32, j as f32, (slab * 6 + k) as f32) * dx;
                    pos.push(p + rng.vec3(Vec3::splat(-0.1 * dx), Vec3::splat(0.1 * dx)));
                }
            }
        }
    }
    let params = SurfaceParams {
        cell: 1.0,
        ..SurfaceParams::default()
    };
    let mut surf = surface(&ctx);
    let whole = surf
        .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
        .unwrap();
    let s = surf.last_stats().unwrap();
    assert!(whole.is_closed_manifold() && s.triangles > 10_000, "{s:?}");
    // A limit that holds the per-point arrays (one window) but not the triangles.
    let limit = 2048 * s.active_bricks as u64;
    assert!(12 * s.triangles as u64 > limit, "{s:?}");
    surf.set_binding_limit(Some(limit));
    let m = surf
        .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
        .unwrap();
    let w = surf.last_stats().unwrap();
    assert!(w.windows == 1 && w.mesh_windows >= 2, "{w:?}");
    assert!(
        m == whole,
        "{} mesh windows: a different mesh",
        w.mesh_windows
    );
    // Down to a third of it: the field in windows, emission in as many or more, each
    // binding the mesh's arrays from its own first vertex and triangle.
    surf.set_binding_limit(Some(limit / 3));
    let m = surf
        .reconstruct(&ctx.device, &ctx.queue, &pos, dx, &params)
        .unwrap();
    let q = surf.last_stats().unwrap();
    assert!(q.windows > 1 && q.mesh_windows >= q.windows, "{q:?}");
    assert!(
        m == whole,
        "{} mesh windows: a different mesh",
        q.mesh_windows
    );
    // The same on a device of that limit.
    let (device, queue) = device_with_binding_limit(&ctx, limit);
    let pipelines = Pipelines::new(&device).unwrap();
    let mut small = GpuSurface::new(
        &device,
        &SurfacePipelines::new(&device, &pipelines).unwrap(),
    );
    let m = small
        .reconstruct(&device, &queue, &pos, dx, &params)
        .unwrap();
    assert!(small.last_stats().unwrap().mesh_windows >= 2);
    assert!(
        m == whole,
        "a different mesh on the device of {limit} bytes"
    );
}
