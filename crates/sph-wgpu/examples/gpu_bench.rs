//! GPU time per pass by timestamp queries, for benches/README.md:
//! `cargo run -p sph-wgpu --example gpu_bench --release [scene] [steps] N...` prints one line
//! per size: particles, cells, mean neighbours, ms/step per pass and in all, and wall time.

use std::time::Instant;

use sph_wgpu::{context, sph_core::scene::Scene, Pipelines, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene_name = args.first().cloned().unwrap_or_else(|| "dam_break".into());
    let steps: u32 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(50);
    let sizes: Vec<usize> = if args.len() > 2 {
        args[2..]
            .iter()
            .map(|s| s.parse())
            .collect::<Result<_, _>>()?
    } else {
        vec![16_000, 64_000]
    };
    let gpu = context::create_headless()?;
    println!("adapter: {}", context::describe(&gpu.info));
    let pipelines = Pipelines::new(&gpu.device)?;
    for n in sizes {
        let scene = Scene::load(&scene_name)?.with_particles(n);
        let mut sim = Simulation::new(&gpu.device, &pipelines, &scene)?;
        let timed = sim.enable_timestamps(&gpu.device, &gpu.queue, steps);
        // Warm-up: shaders compile at their first dispatch on some drivers.
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        sim.step(&mut enc, 5);
        gpu.queue.submit([enc.finish()]);
        let _ = sim.read_pass_times(&gpu.device)?;
        let t0 = Instant::now();
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        sim.step(&mut enc, steps);
        gpu.queue.submit([enc.finish()]);
        gpu.device.poll(wgpu::PollType::wait_indefinitely())?;
        let wall = t0.elapsed().as_secs_f64() * 1e3 / steps as f64;
        let snap = sim.read_particles(&gpu.device, &gpu.queue)?;
        let nb =
            snap.neighbours.iter().map(|&k| k as f64).sum::<f64>() / snap.neighbours.len() as f64;
        let d = sim.diagnostics(&gpu.device, &gpu.queue)?;
        d.check_guards(sim.params(), scene.fluid_height())?;
        print!(
            "{} particles, {} cells, {nb:.1} neighbours: wall {wall:.3} ms/step, {:.3e} particle-steps/s",
            sim.len(),
            sim.num_cells(),
            sim.len() as f64 / (wall * 1e-3)
        );
        if timed {
            if let Some(t) = sim.read_pass_times(&gpu.device)? {
                print!("; GPU {:.3} ms/step:", t.total_ms());
                for (name, ms) in &t.per_step_ms {
                    print!(" {name} {ms:.3}");
                }
            }
        }
        println!();
    }
    Ok(())
}
