//! Wall time per simulated second of the two CPU solvers on a built-in scene (issue 14's
//! comparison): `cargo run --release -p sph-core --example solver_time [SCENE] [SECONDS]`
//! (default: dam_break for 0.25 s). Prints steps, mean Δt, DFSPH's iterations per step and
//! the wall time, with rayon's thread count.

use sph_core::reference::{CpuSolver, DfsphSolver};
use sph_core::scene::Scene;
use sph_core::Solver;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "dam_break".into());
    let seconds: f64 = args.next().map_or(Ok(0.25), |s| s.parse())?;
    let scene = Scene::builtin(&name)?;
    println!(
        "{name}: {} particles, {seconds} s simulated, {} threads",
        scene.particles()?.len(),
        rayon::current_num_threads()
    );
    let t = Instant::now();
    let mut w = CpuSolver::new(&scene)?;
    let steps = (seconds / w.derived().dt as f64).ceil() as u64;
    w.run(steps);
    let wall_w = t.elapsed().as_secs_f64();
    println!(
        "wcsph: {steps} steps, dt {:.3e} s, {wall_w:.2} s wall, {:.1} s wall per simulated second",
        w.derived().dt,
        wall_w / w.time()
    );
    let mut dfsph = scene.clone();
    dfsph.params.solver = Solver::Dfsph;
    let t = Instant::now();
    let mut d = DfsphSolver::new(&dfsph)?;
    d.run_until(seconds)?;
    let wall_d = t.elapsed().as_secs_f64();
    let tot = d.totals();
    println!(
        "dfsph: {} steps, mean dt {:.3e} s ({:.1}x), {:.2} density and {:.2} divergence \
         iterations per step, {wall_d:.2} s wall, {:.1} s wall per simulated second ({:.2}x the \
         weakly compressible solver's)",
        tot.steps,
        d.time() / tot.steps as f64,
        d.time() / tot.steps as f64 / w.derived().dt as f64,
        tot.density_iterations as f64 / tot.steps as f64,
        tot.divergence_iterations as f64 / tot.steps as f64,
        wall_d / d.time(),
        (wall_w / w.time()) / (wall_d / d.time()),
    );
    Ok(())
}
