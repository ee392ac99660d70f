//! A scene run headless on whatever adapter there is, as a crate outside the workspace would
//! (it needs only `sph-wgpu`; `sph_wgpu::sph_core` gives the scenes):
//! `cargo run -p sph-wgpu --example headless --release [scene] [particles]`.

use sph_wgpu::{context, sph_core::scene::Scene, Pipelines, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "dam_break".into());
    let n: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(5000);
    let gpu = context::create_headless()?; // WGPU_ADAPTER_NAME / WGPU_BACKEND, else best GPU, else lavapipe
    println!("adapter: {}", context::describe(&gpu.info));
    let pipelines = Pipelines::new(&gpu.device)?;
    let scene = Scene::load(&name)?.with_particles(n);
    let mut sim = Simulation::new(&gpu.device, &pipelines, &scene)?;
    println!(
        "{} particles, {} cells, dt {:e} s",
        sim.len(),
        sim.num_cells(),
        sim.derived().dt
    );
    for _ in 0..10 {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        sim.step(&mut encoder, 50); // records only
        gpu.queue.submit([encoder.finish()]);
        let d = sim.diagnostics(&gpu.device, &gpu.queue)?; // a GPU reduction, 80 bytes read back
        d.check_guards(sim.params(), scene.fluid_height())?;
        println!(
            "t = {:.4} s  KE = {:.3e} J  v_max = {:.3} m/s",
            sim.time(),
            d.kinetic_energy,
            d.v_max
        );
    }
    let snap = sim.read_particles(&gpu.device, &gpu.queue)?; // ordered by particle id
    println!(
        "particle 0 at {:?}, density {:.1}",
        snap.pos[0], snap.density[0]
    );
    Ok(())
}
