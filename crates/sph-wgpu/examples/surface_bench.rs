//! Mesh time of the fluid's surface, CPU reference against GPU, for the built-in dam break at
//! several particle counts, grid cells and kernels.
//!
//! ```text
//! cargo run --release -p sph-wgpu --example surface_bench -- [PARTICLES,...] [CELLS,...] [REPEATS] [TIMES,...] [KERNELS,...]
//! cargo run --release -p sph-wgpu --example surface_bench -- 65536,262144 0.5,0.25 5 0,0.4 isotropic,anisotropic
//! ```
//!
//! PARTICLES 0 is the scene's own count (4 800). TIMES (default 0) are the simulated seconds
//! of dam break after which the frame is meshed: 0 is the scene's initial block, which fills
//! its bounding box; 0.4 s is the surge hitting the far wall, a splashing frame whose bounding
//! box is partly empty; 0.5 s is `sph run`'s frame 30. A later time is simulated on the GPU
//! first (`Simulation`), in the steps `sph run` takes to its frames at 60 fps
//! (round(60 t) frames of round((1/60)/Δt) steps), and its particle buffer is meshed in place.
//! KERNELS (default both) are `isotropic` and `anisotropic` (`SurfaceKernel`), a row each.
//! The particles are otherwise the scene's initial block, uploaded once into a buffer laid out as the
//! simulation's (48-byte `GpuParticle`), which is what `sph run --mesh` meshes every frame:
//! the GPU time is [`GpuSurface::reconstruct_buffer`], bounds reduction, passes and the mesh's
//! read-back included, first on the staged path (every stage ends in a read-back that sizes
//! the next: its per-stage times are the stage columns), then in one submission after the
//! bounds' (the frame fits the sizes kept from the last one; see
//! `GpuSurface::set_one_submission`), with the submissions and read-backs each path made. The
//! CPU time is `sph_core::surface::reconstruct` on all cores. Each is the median of the
//! repeats after one untimed run (shader compilation, buffer growth).
//!
//! The two meshes are checked to agree: the same volume to 1e-4 (5e-3 for the anisotropic
//! kernel, whose keep step reads the fixed-point field on the GPU), and vertex and triangle
//! counts within what the grid points near the iso value allow, and the two GPU paths'
//! meshes to be the same bit for bit. A row that fails is marked
//! and the bench exits non-zero after the table. The GPU mesh's particles outside it (ray
//! parity, `sph_core::surface::enclosure`) and its volume over N·Δx³ are the last columns.

use sph_core::scene::Scene;
use sph_core::surface::{
    add_ellipsoids, ellipsoid_field, ellipsoids, enclosure, keep_particles, metaball_field,
    reconstruct, surface_grid, SurfaceKernel, SurfaceParams,
};
use sph_wgpu::surface::{GpuSurface, GpuSurfaceError, SurfacePipelines, SurfaceStats};
use sph_wgpu::{context, GpuError, GpuParticle, Pipelines, Simulation};
use std::time::Instant;
use wgpu::util::DeviceExt;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn list<T: std::str::FromStr>(arg: Option<String>, default: &str) -> Vec<T> {
    arg.as_deref()
        .unwrap_or(default)
        .split(',')
        .map(|s| {
            s.trim()
                .parse()
                .unwrap_or_else(|_| panic!("cannot parse {s:?}"))
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let counts: Vec<usize> = list(args.next(), "65536,262144");
    let cells: Vec<f32> = list(args.next(), "0.5,0.25");
    let repeats: usize = args.next().map_or(Ok(5), |s| s.parse())?;
    let times: Vec<f64> = list(args.next(), "0");
    let kernels: Vec<SurfaceKernel> = list::<String>(args.next(), "isotropic,anisotropic")
        .iter()
        .map(|k| match k.as_str() {
            "isotropic" => SurfaceKernel::Isotropic,
            "anisotropic" => SurfaceKernel::Anisotropic,
            other => panic!("kernel {other:?} is not isotropic or anisotropic"),
        })
        .collect();
    let gpu = context::create_headless()?;
    let pipelines = Pipelines::new(&gpu.device)?;
    let mut surface = GpuSurface::new(
        &gpu.device,
        &SurfacePipelines::new(&gpu.device, &pipelines)?,
    );
    println!("GPU: {}", context::describe(&gpu.info));
    println!(
        "CPU: {} threads",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "| particles | t [s] | kernel (splat) | cell [Δx] | grid points | active bricks | triangles | CPU ms | GPU ms, staged | GPU stages ms (bounds, ellipsoids, bricks, field, emit) | GPU ms, one submission (bounds; the rest; its passes by timestamp: ellipsoids, bricks, field, emit) | submissions / read-backs (staged; one) | CPU/GPU (one) | GPU − CPU triangles (points within 1e-5 of iso) | GPU mesh: particles outside | volume / NΔx³ |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut disagreements = 0;
    for (&n, &time) in counts
        .iter()
        .flat_map(|n| times.iter().map(move |t| (n, t)))
    {
        let scene = Scene::builtin("dam_break")?.with_particles(n);
        let spacing = scene.params.spacing;
        // Either the scene's initial block in a buffer of its own, or the simulation's own
        // buffer after `time` seconds of dam break.
        let mut sim = None;
        let mut own = None;
        let pos: Vec<glam::Vec3> = if time > 0.0 {
            let mut s = Simulation::new(&gpu.device, &pipelines, &scene)?;
            // Untimed steps run in one compute pass per submission: the quickest way there.
            s.disable_timestamps();
            let per_frame = ((1.0 / 60.0) / s.derived().dt as f64).round().max(1.0) as u32;
            let mut left = (time * 60.0).round() as u32 * per_frame;
            while left > 0 {
                let k = left.min(100);
                let mut enc = gpu.device.create_command_encoder(&Default::default());
                s.step(&mut enc, k);
                gpu.queue.submit([enc.finish()]);
                left -= k;
            }
            let pos = s.read_particles(&gpu.device, &gpu.queue)?.pos;
            sim = Some(s);
            pos
        } else {
            let pos: Vec<glam::Vec3> = scene.particles()?.iter().map(|p| p.pos).collect();
            let gpu_particles: Vec<GpuParticle> = pos
                .iter()
                .enumerate()
                .map(|(i, p)| GpuParticle::new(*p, glam::Vec3::ZERO, i as u32))
                .collect();
            own = Some(
                gpu.device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("bench.particles"),
                        contents: bytemuck::cast_slice(&gpu_particles),
                        usage: wgpu::BufferUsages::STORAGE,
                    }),
            );
            pos
        };
        let buffer = own
            .as_ref()
            .or(sim.as_ref().map(Simulation::particle_buffer))
            .expect("a particle buffer");
        let t_label = sim.as_ref().map_or(0.0, Simulation::time);
        for (&kernel, &cell) in kernels
            .iter()
            .flat_map(|k| cells.iter().map(move |c| (k, c)))
        {
            let params = SurfaceParams {
                cell,
                kernel,
                ..SurfaceParams::default()
            };
            let mut cpu_ms = Vec::new();
            let mut cpu_mesh = None;
            for k in 0..=repeats {
                let t = Instant::now();
                let m = reconstruct(&pos, spacing, &params)?;
                if k > 0 {
                    cpu_ms.push(t.elapsed().as_secs_f64() * 1e3);
                }
                cpu_mesh = Some(m);
            }
            let cpu_mesh = cpu_mesh.expect("at least one run");
            let label = kernel.name();
            // The staged path, then one submission (its untimed first run already has the
            // staged runs' sizes).
            let mut runs = Vec::new();
            for one in [false, true] {
                surface.set_one_submission(one);
                let (mut gpu_ms, mut stages, mut pass_ms) = (Vec::new(), Vec::new(), Vec::new());
                let mut last = None;
                for k in 0..=repeats {
                    let t = Instant::now();
                    let m = surface.reconstruct_buffer(
                        &gpu.device,
                        &gpu.queue,
                        buffer,
                        std::mem::size_of::<GpuParticle>() as u64,
                        pos.len() as u32,
                        spacing,
                        &params,
                    );
                    // A size past this adapter's limits is a row of its own, not the end of
                    // the table: the CPU time still stands.
                    let m = match m {
                        Err(GpuSurfaceError::Gpu(e @ GpuError::TooLarge { .. })) => {
                            println!(
                                "| {} | {t_label:.3} | {} | {cell} | {} | | {} | {:.1} | — | not on this adapter: {e} | | | | | | |",
                                pos.len(),
                                label,
                                surface_grid(&pos, spacing, &params)?.map_or(0, |g| g.len()),
                                cpu_mesh.triangle_count(),
                                median(cpu_ms.clone()),
                            );
                            break;
                        }
                        m => m?,
                    };
                    let st = surface.last_stats().expect("a mesh");
                    if k > 0 {
                        gpu_ms.push(t.elapsed().as_secs_f64() * 1e3);
                        let [b, k, f, e] = st.stage_ms;
                        stages.push([b, st.anisotropy_ms, k, f, e]);
                        pass_ms.push(st.gpu_stage_ms);
                    }
                    last = Some((m, st));
                }
                let Some(last) = last.filter(|_| !gpu_ms.is_empty()) else {
                    break;
                };
                runs.push((gpu_ms, stages, pass_ms, last));
            }
            let Ok([staged, one]) = <[_; 2]>::try_from(runs) else {
                continue;
            };
            let (gpu_ms, stages, _, (gpu_mesh, stats)) = staged;
            let (one_ms, one_stages, one_stages_gpu, (one_mesh, one_stats)) = one;
            // The GPU sums its field in fixed point with the adapter's own sqrt; the CPU sums
            // in f32. A grid point whose field lies within rounding of the iso value may fall
            // on either side. Flipping one point changes the crossings of its 6 edges and the
            // cases of its 8 cells (at most 4 triangles each): that bounds how far the counts
            // may differ. Anything past it is a fault, not rounding.
            let near = near_iso_points(&pos, spacing, &params)?;
            let dv = gpu_mesh.positions.len().abs_diff(cpu_mesh.positions.len());
            let dt = gpu_mesh
                .triangle_count()
                .abs_diff(cpu_mesh.triangle_count());
            let volume_tolerance = match kernel {
                SurfaceKernel::Isotropic => 1e-4,
                SurfaceKernel::Anisotropic => 5e-3,
            };
            let agree = dv <= 4 + 6 * near
                && dt <= 4 + 32 * near
                && (gpu_mesh.volume() / cpu_mesh.volume() - 1.0).abs() < volume_tolerance
                && one_mesh == gpu_mesh
                && one_stats.one_submission;
            if !agree {
                disagreements += 1;
            }
            let stage: Vec<String> = (0..5)
                .map(|s| format!("{:.1}", median(stages.iter().map(|t| t[s]).collect())))
                .collect();
            let (c, g, o) = (median(cpu_ms.clone()), median(gpu_ms), median(one_ms));
            let one_stage = |s: usize| median(one_stages.iter().map(|t: &[f64; 5]| t[s]).collect());
            let traffic = |s: &SurfaceStats| format!("{} / {}", s.submissions, s.read_backs);
            let passes = (0..4)
                .map(|k| {
                    let v: Vec<f64> = one_stages_gpu
                        .iter()
                        .filter_map(|t| t.map(|t| t[k]))
                        .collect();
                    if v.is_empty() {
                        "—".to_string()
                    } else {
                        format!("{:.1}", median(v))
                    }
                })
                .collect::<Vec<_>>()
                .join(", ");
            let inside = enclosure(&gpu_mesh, &pos, 0.5 * spacing);
            let fluid = pos.len() as f64 * (spacing as f64).powi(3);
            println!(
                "| {} | {t_label:.3} | {} | {cell} | {} | {} / {}{} | {} | {c:.1} | {g:.1} | {} | {o:.1} ({:.1}; {:.1}; {passes}) | {}; {} | {:.2} | {} ({near}){} | {:.2}% | {:.3} |",
                pos.len(),
                label,
                stats.grid.len(),
                stats.active_bricks,
                stats.bricks,
                match (stats.windows, stats.mesh_windows) {
                    (1, 0 | 1) => String::new(),
                    (w, m) if m == w => format!(" in {w} windows"),
                    (w, m) => format!(" in {w} windows ({m} for the mesh)"),
                },
                gpu_mesh.triangle_count(),
                stage.join(", "),
                one_stage(0),
                one_stage(4),
                traffic(&stats),
                traffic(&one_stats),
                c / o,
                gpu_mesh.triangle_count() as i64 - cpu_mesh.triangle_count() as i64,
                if agree { "" } else { " **disagree**" },
                100.0 * inside.outside as f64 / pos.len() as f64,
                gpu_mesh.volume() / fluid,
            );
        }
    }
    if disagreements > 0 {
        return Err(
            format!("{disagreements} GPU meshes disagree with the CPU's past rounding").into(),
        );
    }
    Ok(())
}

/// Grid points whose CPU field lies within 1e-5 of the raw iso value, relative: those that
/// rounding may put on either side. (The GPU's and the CPU's field differ by about 1e-7 of
/// it; 1e-5 leaves room for an adapter whose sqrt is a few ulp off.)
fn near_iso_points(
    pos: &[glam::Vec3],
    spacing: f32,
    params: &SurfaceParams,
) -> Result<usize, Box<dyn std::error::Error>> {
    let Some(grid) = surface_grid(pos, spacing, params)? else {
        return Ok(0);
    };
    let iso = params.raw_iso();
    let radius = params.radius * spacing;
    let field = match params.kernel {
        SurfaceKernel::Isotropic => metaball_field(pos, &grid, radius),
        SurfaceKernel::Anisotropic => {
            // `reconstruct`'s field.
            let a = &params.anisotropy;
            let mut field = ellipsoid_field(&ellipsoids(pos, spacing, radius, a), &grid);
            let extra = keep_particles(&field, pos, radius, a.keep * iso, a);
            add_ellipsoids(&mut field, &extra);
            field
        }
    };
    Ok(field
        .values
        .iter()
        .filter(|v| ((*v - iso) / iso).abs() < 1e-5)
        .count())
}
