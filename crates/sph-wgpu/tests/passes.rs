//! Each GPU stage against its CPU twin (`sph_core::reference::<stage>`) on
//! random, non-symmetric input: a box off the origin with unequal sides, particles anywhere in
//! it (walls, edges and corners included), random velocities, accelerations and ids.
//! Exact for hash, histogram, scan, sort and ranges; a relative tolerance for the floats.

mod common;

use common::{gpu, run, Rng};
use glam::{Vec3, Vec3A};
use sph_core::grid::{CellIndex, Grid};
use sph_core::kernels::Kernels;
use sph_core::reference::{self as twins, hash, Constants};
use sph_core::scene::InitialParticle;
use sph_core::{Formulation, SimParams};
use sph_wgpu::scan::{scan_cpu, PrefixScan};
use sph_wgpu::{
    GpuContext, GpuParams, GpuParticle, IndexBuffer, ParticleBuffer, Pipelines, Simulation, Stage,
};
use wgpu::util::DeviceExt;

fn params(formulation: Formulation, wall_correction: bool, clamp_pressure: bool) -> SimParams {
    walled(formulation, wall_correction, clamp_pressure, true)
}

fn walled(
    formulation: Formulation,
    wall_correction: bool,
    clamp_pressure: bool,
    no_slip: bool,
) -> SimParams {
    SimParams {
        spacing: 0.01,
        h: 0.02,
        box_min: Vec3::new(-0.13, 0.05, 0.2),
        box_max: Vec3::new(0.11, 0.21, 0.29),
        formulation,
        wall_correction,
        clamp_pressure,
        no_slip,
        viscosity: 0.1,
        ..SimParams::default()
    }
}

/// A random state: about 25 particles per h-sphere, so each sees a real neighbourhood.
fn random_state(p: &SimParams, n: u32, rng: &mut Rng) -> Vec<GpuParticle> {
    let ids = rng.permutation(n);
    (0..n as usize)
        .map(|i| {
            let mut pos = rng.vec3(p.box_min, p.box_max);
            // Some particles exactly on a wall or in a corner, where the mirrors combine.
            if i % 97 == 0 {
                pos.x = p.box_min.x;
            }
            if i % 89 == 0 {
                pos = p.box_max;
            }
            let vel = rng.vec3(Vec3::splat(-1.0), Vec3::splat(1.0));
            let acc = rng.vec3(Vec3::splat(-20.0), Vec3::splat(20.0));
            GpuParticle {
                pos: pos.to_array(),
                id: ids[i],
                vel: vel.to_array(),
                density: rng.range(900.0, 1100.0),
                acc: acc.to_array(),
                pressure: rng.range(0.0, 5000.0),
            }
        })
        .collect()
}

fn sim_for(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    p: SimParams,
    state: &[GpuParticle],
) -> Simulation {
    let init: Vec<InitialParticle> = state
        .iter()
        .map(|q| InitialParticle {
            pos: Vec3::from(q.pos),
            vel: Vec3::ZERO,
        })
        .collect();
    let sim = Simulation::from_particles(&ctx.device, pipelines, p, &init).unwrap();
    sim.write_raw(&ctx.queue, state);
    sim
}

fn pos_of(state: &[GpuParticle]) -> Vec<Vec3A> {
    state.iter().map(|q| Vec3A::from(q.pos)).collect()
}

/// |a − b| ≤ rel·|b| + abs, or the index and values of the worst offender.
fn close(a: f32, b: f32, rel: f32, abs: f32) -> bool {
    (a - b).abs() <= rel * b.abs() + abs
}

#[test]
fn sort_passes_are_exact() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let p = params(Formulation::Consistent, true, true);
    let n = 9000;
    let state = random_state(&p, n, &mut Rng(7));
    let sim = sim_for(&ctx, &pipelines, p, &state);
    let grid = Grid::new(p.box_min, p.box_max, p.h);
    assert_eq!(sim.grid(), &grid);
    assert!(
        grid.dims.x != grid.dims.y && grid.dims.y != grid.dims.z,
        "{:?}",
        grid.dims
    );

    run(&ctx, |enc| {
        for s in [
            Stage::Hash,
            Stage::Scan,
            Stage::Scatter,
            Stage::Ranges,
            Stage::Reorder,
        ] {
            sim.record_stage(enc, s);
        }
    });
    let read = |w| sim.read_index(&ctx.device, &ctx.queue, w).unwrap();

    let mut hashes = Vec::new();
    twins::hash(&grid, &pos_of(&state), &mut hashes);
    assert_eq!(read(IndexBuffer::Hashes), hashes, "hash");

    let mut counts = Vec::new();
    hash::count(&hashes, grid.num_cells(), &mut counts);
    assert_eq!(counts.iter().sum::<u32>(), n, "histogram twin");
    assert_eq!(read(IndexBuffer::Counts), counts, "histogram");

    let mut index = CellIndex::default();
    twins::scan(&counts, &mut index.cell_start);
    twins::scatter(&hashes, &index.cell_start, &mut index.order);
    twins::ranges(&index.cell_start, &counts, &mut index.cell_end);
    assert_eq!(
        read(IndexBuffer::CellStart),
        index.cell_start,
        "scan (cell start)"
    );
    assert_eq!(
        read(IndexBuffer::Order),
        index.order,
        "scatter (stable order)"
    );
    assert_eq!(
        read(IndexBuffer::CellEnd),
        index.cell_end,
        "ranges (cell end)"
    );

    let sorted = sim
        .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::Sorted)
        .unwrap();
    let mut expect = Vec::new();
    twins::reorder(&index.order, &state, &mut expect);
    // The split sorted copy carries no acceleration (forces computes it) and no pressure (its
    // readers take it from the density): everything else is the twin's, bit for bit.
    for q in &mut expect {
        q.acc = [0.0; 3];
        q.pressure = 0.0;
    }
    assert_eq!(sorted, expect, "reorder");

    // Crowded cells are where atomic arrival order varies; the rank pass must hide it.
    let crowded = counts.iter().filter(|&&c| c >= 3).count();
    assert!(crowded > 100, "only {crowded} cells hold ≥ 3 particles");
    run(&ctx, |enc| {
        for s in [Stage::Hash, Stage::Scan, Stage::Scatter] {
            sim.record_stage(enc, s);
        }
    });
    assert_eq!(read(IndexBuffer::Order), index.order, "scatter, second run");
}

#[test]
fn all_particles_in_one_cell_sort_stably() {
    // The worst case of the rank pass: one crowded cell (every particle clamped into it).
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let p = params(Formulation::Consistent, true, true);
    let mut rng = Rng(3);
    let mut state = random_state(&p, 700, &mut rng);
    for (i, q) in state.iter_mut().enumerate() {
        q.pos = if i % 2 == 0 {
            p.box_min.to_array()
        } else {
            (p.box_min + Vec3::splat(0.001 * rng.f32())).to_array()
        };
    }
    let sim = sim_for(&ctx, &pipelines, p, &state);
    run(&ctx, |enc| {
        for s in [Stage::Hash, Stage::Scan, Stage::Scatter, Stage::Ranges] {
            sim.record_stage(enc, s);
        }
    });
    let order = sim
        .read_index(&ctx.device, &ctx.queue, IndexBuffer::Order)
        .unwrap();
    assert_eq!(order, (0..700).collect::<Vec<u32>>());
    let end = sim
        .read_index(&ctx.device, &ctx.queue, IndexBuffer::CellEnd)
        .unwrap();
    assert_eq!(end[0], 700);
    assert!(end[1..].iter().all(|&e| e == 700));
}

#[test]
fn prefix_scan_of_any_length_is_exact() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut rng = Rng(11);
    // 1 and 256 are one level; 257 and 65_536 two; 65_537 and 1_000_003 three.
    for (len, levels) in [
        (0u32, 0usize),
        (1, 1),
        (255, 1),
        (256, 1),
        (257, 2),
        (65_536, 2),
        (65_537, 3),
        (1_000_003, 3),
    ] {
        let input: Vec<u32> = (0..len).map(|_| rng.below(9)).collect();
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        let a = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("test.scan.in"),
                contents: bytemuck::cast_slice(if len == 0 { &[0u32][..] } else { &input }),
                usage,
            });
        let b = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("test.scan.out"),
            size: 4 * len.max(1) as u64,
            usage,
            mapped_at_creation: false,
        });
        let scan = PrefixScan::new(&ctx.device, &pipelines, &a, &b, len).unwrap();
        assert_eq!(scan.levels(), levels, "levels for {len}");
        run(&ctx, |enc| {
            let mut pass = enc.begin_compute_pass(&Default::default());
            scan.record(&pipelines, &mut pass);
        });
        let got: Vec<u32> =
            sph_wgpu::readback::read_buffer(&ctx.device, &ctx.queue, &b, 0, len as usize, "scan")
                .unwrap();
        assert_eq!(got, scan_cpu(&input), "scan of {len}");
    }
}

/// Density and forces of every formulation and wall setting against the CPU twins.
#[test]
fn density_and_forces_match_the_cpu_twins() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut rng = Rng(5);
    for (formulation, walls, clamp, no_slip) in [
        (Formulation::Consistent, true, true, true),
        (Formulation::Consistent, true, true, false),
        (Formulation::Consistent, false, false, true),
        (Formulation::Classic, true, true, true),
        (Formulation::Classic, true, false, false),
        (Formulation::Classic, false, true, true),
    ] {
        let what = format!("{formulation:?}, walls {walls}, clamp {clamp}, no-slip {no_slip}");
        let p = walled(formulation, walls, clamp, no_slip);
        let state = random_state(&p, 6000, &mut rng);
        let sim = sim_for(&ctx, &pipelines, p, &state);
        run(&ctx, |enc| {
            for s in [
                Stage::Hash,
                Stage::Scan,
                Stage::Scatter,
                Stage::Reorder,
                Stage::Ranges,
                Stage::Density,
            ] {
                sim.record_stage(enc, s);
            }
        });
        let grid = *sim.grid();
        let c = Constants::new(&p, sim.derived().mass);
        let start = sim
            .read_index(&ctx.device, &ctx.queue, IndexBuffer::CellStart)
            .unwrap();
        let end = sim
            .read_index(&ctx.device, &ctx.queue, IndexBuffer::CellEnd)
            .unwrap();
        let index = CellIndex {
            order: Vec::new(),
            cell_start: start,
            cell_end: end,
        };
        let sorted = sim
            .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::Sorted)
            .unwrap();
        let nb = sim
            .read_index(&ctx.device, &ctx.queue, IndexBuffer::Neighbours)
            .unwrap();
        let pos = pos_of(&sorted);
        let n = pos.len();
        let (mut rho, mut pr, mut cnt) = (vec![0.0; n], vec![0.0; n], vec![0u32; n]);
        twins::density(&c, &grid, &index, &pos, &mut rho, &mut pr, &mut cnt);
        let mut worst = 0.0f32;
        for i in 0..n {
            let g = sorted[i].density;
            worst = worst.max((g - rho[i]).abs() / rho[i]);
            assert!(
                close(g, rho[i], 2e-5, 0.0),
                "{what}: density {i}: gpu {g} cpu {}",
                rho[i]
            );
        }
        let mismatched = (0..n).filter(|&i| nb[i] != cnt[i]).count();
        assert!(
            mismatched <= n / 1000,
            "{what}: {mismatched} neighbour counts differ"
        );
        let mean_nb = cnt.iter().sum::<u32>() as f32 / n as f32;
        assert!(mean_nb > 15.0, "{what}: mean neighbours {mean_nb}");
        eprintln!(
            "{what}: density worst relative error {worst:e}, {mismatched} neighbour counts differ"
        );

        // Forces from the GPU's own density and pressure, so this compares the force pass alone.
        run(&ctx, |enc| sim.record_stage(enc, Stage::Forces));
        let out = sim
            .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
            .unwrap();
        // The sorted copy stores no pressure: forces takes each one from the density, and
        // writes it with the particle to the state buffer.
        for i in 0..n {
            assert!(
                close(out[i].pressure, pr[i], 2e-3, 1e-3 * p.stiffness),
                "{what}: pressure {i}: gpu {} cpu {}",
                out[i].pressure,
                pr[i]
            );
            assert_eq!(out[i].density.to_bits(), sorted[i].density.to_bits());
        }
        let vel: Vec<Vec3A> = sorted.iter().map(|q| Vec3A::from(q.vel)).collect();
        let rho_g: Vec<f32> = sorted.iter().map(|q| q.density).collect();
        let pr_g: Vec<f32> = out.iter().map(|q| q.pressure).collect();
        let mut acc = vec![Vec3A::ZERO; n];
        twins::forces(&c, &grid, &index, &pos, &vel, &rho_g, &pr_g, &mut acc);
        let scale = acc.iter().map(|a| a.length()).sum::<f32>() / n as f32;
        let mut worst = 0.0f32;
        for i in 0..n {
            let (g, e) = (Vec3A::from(out[i].acc), acc[i]);
            // Random positions put pairs almost on top of each other: the sums cancel a lot,
            // so the error is measured against the particle's |a| plus a small part of the mean.
            let err = (g - e).length() / (e.length() + 1e-3 * scale);
            worst = worst.max(err);
            assert!(err < 1e-4, "{what}: acceleration {i}: gpu {g} cpu {e}");
            // The rest of the particle is carried through unchanged.
            assert_eq!(
                (out[i].pos, out[i].id, out[i].vel),
                (sorted[i].pos, sorted[i].id, sorted[i].vel)
            );
        }
        eprintln!("{what}: acceleration worst relative error {worst:e} (mean |a| {scale})");
    }
}

#[test]
fn integrate_matches_the_cpu_twin_and_keeps_particles_inside() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let p = params(Formulation::Consistent, true, true);
    let mut rng = Rng(13);
    let mut state = random_state(&p, 5000, &mut rng);
    let sim0 = sim_for(&ctx, &pipelines, p, &state);
    let dt = sim0.derived().dt;
    // Fast enough that many particles cross a wall within the step.
    let vmax = 0.2 * (p.box_max - p.box_min).min_element() / dt;
    for q in &mut state {
        q.vel = rng.vec3(Vec3::splat(-vmax), Vec3::splat(vmax)).to_array();
    }
    let sim = sim_for(&ctx, &pipelines, p, &state);
    run(&ctx, |enc| sim.record_stage(enc, Stage::Integrate));
    let out = sim
        .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::State)
        .unwrap();
    let c = Constants::new(&p, sim.derived().mass);
    let mut pos = pos_of(&state);
    let mut vel: Vec<Vec3A> = state.iter().map(|q| Vec3A::from(q.vel)).collect();
    let acc: Vec<Vec3A> = state.iter().map(|q| Vec3A::from(q.acc)).collect();
    twins::integrate(&c, dt, &mut pos, &mut vel, &acc);
    let mut bounced = 0;
    for i in 0..state.len() {
        let (gx, gv) = (Vec3A::from(out[i].pos), Vec3A::from(out[i].vel));
        assert!(
            (gx - pos[i]).abs().max_element() <= 1e-6,
            "position {i}: gpu {gx} cpu {}",
            pos[i]
        );
        assert!(
            (gv - vel[i]).length() <= 1e-5 * (vel[i].length() + 1.0),
            "velocity {i}: gpu {gv} cpu {}",
            vel[i]
        );
        assert!(
            gx.cmpge(p.box_min.into()).all() && gx.cmple(p.box_max.into()).all(),
            "{i} left the box: {gx}"
        );
        if Vec3A::from(state[i].vel).signum() != gv.signum() {
            bounced += 1;
        }
    }
    assert!(bounced > 500, "only {bounced} particles hit a wall");
}

/// Runs `shaders/kernel_probe.wgsl` (the WGSL kernels of `shared/kernels.wgsl`) over `samples`
/// ([r², ρi, pi, ρj, pj] each) with the parameter block `params`; returns [density kernel,
/// gradient factor, pressure factor, viscosity factor] of each.
fn probe_kernels(ctx: &GpuContext, params: &GpuParams, samples: &[[f32; 5]]) -> Vec<[f32; 4]> {
    use wgpu::BufferUsages as U;
    let device = &ctx.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("test.kernel_probe"),
        source: wgpu::ShaderSource::Wgsl(sph_wgpu::shaders::source("kernel_probe").into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("test.kernel_probe"),
        layout: None,
        module: &module,
        entry_point: Some("probe"),
        compilation_options: Default::default(),
        cache: None,
    });
    let init = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("test.kernel_probe"),
            contents,
            usage,
        })
    };
    let uniform = init(&params.to_bytes(), U::UNIFORM);
    let input = init(bytemuck::cast_slice(samples), U::STORAGE);
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test.kernel_probe.out"),
        size: 16 * samples.len() as u64,
        usage: U::STORAGE | U::COPY_SRC,
        mapped_at_creation: false,
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("test.kernel_probe"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: output.as_entire_binding(),
            },
        ],
    });
    run(ctx, |enc| {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups((samples.len() as u32).div_ceil(256), 1, 1);
    });
    sph_wgpu::readback::read_buffer(
        &ctx.device,
        &ctx.queue,
        &output,
        0,
        samples.len(),
        "kernels",
    )
    .unwrap()
}

/// Distance between two f32s in units in the last place (both finite, same sign).
fn ulps(a: f32, b: f32) -> u32 {
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
}

/// The WGSL kernels (`shaders/shared/kernels.wgsl`) against `sph_core::kernels::Kernels` at
/// many distances: both formulations, several h, random distances over the whole support
/// (not on a lattice, so no symmetry hides an error) and random, unequal densities and
/// pressures. Bit-exact on lavapipe (the expressions are the same, in the same order); other
/// adapters may round a division or square root differently, so they get 4 ulp.
#[test]
fn wgsl_kernels_match_the_cpu_kernels() {
    let ctx = gpu();
    let lavapipe = ctx.info.name.contains("llvmpipe");
    let tolerance = if lavapipe { 0 } else { 4 };
    let mut rng = Rng(17);
    for formulation in [Formulation::Consistent, Formulation::Classic] {
        for h in [0.0037f32, 0.02, 0.31] {
            let p = SimParams {
                spacing: h / 2.0,
                h,
                formulation,
                ..walled(formulation, true, true, true)
            };
            let derived = p.derive(0.0).unwrap();
            let grid = Grid::new(p.box_min, p.box_max, p.h);
            let block = GpuParams::new(&p, &derived, &grid, 1);
            let k = Kernels::new(formulation, h, p.gradient_correction());
            let samples: Vec<[f32; 5]> = (0..4096)
                .map(|_| {
                    let len = h * rng.range(1e-4, 1.0);
                    [
                        len * len,
                        rng.range(700.0, 1300.0),
                        rng.range(0.0, 5000.0),
                        rng.range(700.0, 1300.0),
                        rng.range(0.0, 5000.0),
                    ]
                })
                .collect();
            let got = probe_kernels(&ctx, &block, &samples);
            let mut worst = 0;
            for (s, g) in samples.iter().zip(&got) {
                let [r2, rhoi, pi, rhoj, pj] = *s;
                let len = r2.sqrt();
                let want = [
                    k.density(r2),
                    k.gradient_factor(len),
                    k.pressure_factor(pi, rhoi, pj, rhoj),
                    k.viscosity_factor(len, rhoi, rhoj),
                ];
                for (what, (g, w)) in ["density", "gradient", "pressure", "viscosity"]
                    .iter()
                    .zip(g.iter().zip(want))
                {
                    let d = ulps(*g, w);
                    worst = worst.max(d);
                    assert!(
                        d <= tolerance,
                        "{formulation:?} h={h}: {what} kernel at r²={r2}: gpu {g} cpu {w} ({d} ulp)"
                    );
                }
            }
            eprintln!(
                "{formulation:?} h={h}: worst {worst} ulp over {} pairs",
                samples.len()
            );
        }
    }
}

/// One stage on the CPU between GPU stages: the GPU sorts, the CPU density twin runs on the
/// GPU's sorted particles and ranges, its output is uploaded, and the GPU forces follow. The
/// result equals the all-GPU step bit for bit, so any stage can be swapped for its twin to
/// find the one that diverges.
#[test]
fn a_cpu_stage_between_gpu_stages_gives_the_all_gpu_result() {
    let ctx = gpu();
    let pipelines = Pipelines::new(&ctx.device).unwrap();
    let mut rng = Rng(23);
    let sort = [
        Stage::Hash,
        Stage::Scan,
        Stage::Scatter,
        Stage::Reorder,
        Stage::Ranges,
    ];
    for formulation in [Formulation::Consistent, Formulation::Classic] {
        let p = params(formulation, true, true);
        let state = random_state(&p, 5000, &mut rng);
        let all_gpu = sim_for(&ctx, &pipelines, p, &state);
        run(&ctx, |enc| {
            for s in sort.into_iter().chain([Stage::Density, Stage::Forces]) {
                all_gpu.record_stage(enc, s);
            }
        });
        let mixed = sim_for(&ctx, &pipelines, p, &state);
        run(&ctx, |enc| {
            for s in sort {
                mixed.record_stage(enc, s);
            }
        });
        let read = |w| mixed.read_index(&ctx.device, &ctx.queue, w).unwrap();
        let index = CellIndex {
            order: Vec::new(),
            cell_start: read(IndexBuffer::CellStart),
            cell_end: read(IndexBuffer::CellEnd),
        };
        let mut sorted = mixed
            .read_raw(&ctx.device, &ctx.queue, ParticleBuffer::Sorted)
            .unwrap();
        let n = sorted.len();
        let (mut rho, mut pr, mut nb) = (vec![0.0; n], vec![0.0; n], vec![0u32; n]);
        let c = Constants::new(&p, mixed.derived().mass);
        twins::density(
            &c,
            mixed.grid(),
            &index,
            &pos_of(&sorted),
            &mut rho,
            &mut pr,
            &mut nb,
        );
        for (q, (rho, pr)) in sorted.iter_mut().zip(rho.iter().zip(&pr)) {
            q.density = *rho;
            q.pressure = *pr;
        }
        mixed.write_particles(&ctx.queue, ParticleBuffer::Sorted, &sorted);
        mixed.write_index(&ctx.queue, IndexBuffer::Neighbours, &nb);
        run(&ctx, |enc| mixed.record_stage(enc, Stage::Forces));
        let raw = |sim: &Simulation, w| sim.read_raw(&ctx.device, &ctx.queue, w).unwrap();
        let expect = raw(&all_gpu, ParticleBuffer::State);
        let got = raw(&mixed, ParticleBuffer::State);
        let bits = |v: &[GpuParticle]| -> Vec<u32> {
            v.iter()
                .flat_map(|q| {
                    bytemuck::cast_slice::<GpuParticle, u32>(std::slice::from_ref(q)).to_vec()
                })
                .collect()
        };
        assert_eq!(
            bits(&got),
            bits(&expect),
            "{formulation:?}: state after forces"
        );
        let neighbours = |sim: &Simulation| {
            sim.read_index(&ctx.device, &ctx.queue, IndexBuffer::Neighbours)
                .unwrap()
        };
        assert_eq!(
            neighbours(&mixed),
            neighbours(&all_gpu),
            "{formulation:?}: neighbours"
        );
    }
}
