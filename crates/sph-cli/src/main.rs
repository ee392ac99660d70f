//! `sph`: run SPH scenes headless, benchmark the solvers, list the built-in scenes.

mod adapters;
mod backend;
mod bench;
mod folder_lock;
mod frames;
mod gpu;
mod gpu_dfsph;
mod interrupt;
mod mesh;
mod plot;
mod png;
mod run;
mod say;
mod scenes;
mod solve_stats;
mod solver_args;
mod sweep;
mod writer_thread;

use clap::{Parser, Subcommand};
use std::io::Write;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "sph",
    version,
    about = "SPH fluid simulator: run scenes headless, benchmark the solvers",
    after_help = "Results go to stdout, progress, notes and errors to stderr. A closed stdout \
                  (`sph run … | head -1`) only ends the printing: the command still does all \
                  its work, writes its files and exits 0."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in scenes, one line each (or print one's TOML file with --show).
    Scenes(scenes::ScenesArgs),
    /// Simulate a scene and write one particle file per frame plus summary.json.
    ///
    /// Ctrl-C or SIGTERM stops the run within a fraction of a second, between two chunks of
    /// steps: the frames written so far stay, summary.json says "interrupted": true, and the
    /// exit status is 130 for either signal. A second one quits at once.
    Run(run::RunArgs),
    /// Time solver steps: ms per step, per pass, particle·steps/s.
    Bench(bench::BenchArgs),
    /// List every adapter wgpu sees: name, backend, type, driver.
    Adapters,
    /// Write the surface mesh (OBJ or PLY) of a particle file (PLY, VTK or XYZ).
    ///
    /// Ctrl-C or SIGTERM stops a sequence between two meshes, the finished meshes kept, exit
    /// status 130. The temporaries a killed `sph` left in the output folder are removed.
    Mesh(mesh::MeshArgs),
    /// Draw a run's validations as PNG charts from its summary.json and last frame: the
    /// surge front against Martin & Moyce, the pressure against ρ0·g·depth, the energies,
    /// the force on each mesh obstacle.
    ///
    /// Writes plot_front.png, plot_pressure.png, plot_energy.png and, with mesh obstacles,
    /// plot_force.png into the run folder (or --out). Text is drawn with a font shipped in the binary: no system font is needed.
    Plot(plot::PlotArgs),
}

fn main() -> ExitCode {
    sph_wgpu::context::quiet_device_select();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Scenes(args) => scenes::scenes(args),
        Command::Run(args) => run::run(args),
        Command::Bench(args) => bench::bench(args),
        Command::Adapters => adapters::adapters(),
        Command::Mesh(args) => mesh::mesh(args),
        Command::Plot(args) => plot::plot(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed stderr loses the message, never the exit status.
            let _ = writeln!(std::io::stderr(), "error: {}", message(&e));
            // 128 + SIGINT, as a shell reports a process ended by Ctrl-C (SIGTERM too).
            if e.downcast_ref::<interrupt::Interrupted>().is_some() {
                ExitCode::from(interrupt::EXIT_STATUS)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// The error and its causes on one line, each cause once (some errors repeat their source's
/// text in their own message).
fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out
}
