//! `sph plot DIR`: the validations of a run as PNG charts, from its summary.json and its last
//! particle frame: the surge front against Martin & Moyce's (1952) experiment
//! (`plot_front.png`), the pressure against ρ0·g·depth (`plot_pressure.png`, for a resting
//! pool), and the energies over time (`plot_energy.png`).
//!
//! [`sources`] reads the run into series, [`chart`] draws and writes them.

mod chart;
mod sources;

use anyhow::Result;
use chart::{Chart, Mark, Series};
use clap::Args;
use plotters::chart::SeriesLabelPosition;
use plotters::style::RGBColor;
use sources::RunSummary;
use sph_suite::validation::MARTIN_MOYCE_FRONT;
use std::path::{Path, PathBuf};

/// The files `sph plot` writes, in its run folder by default (a later `sph run` into the
/// folder removes them with the run's other files).
pub const PLOT_NAMES: [&str; 3] = ["plot_front.png", "plot_pressure.png", "plot_energy.png"];

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A run folder of `sph run` (its summary.json and particle frames).
    pub dir: PathBuf,
    /// Folder to write the pictures into [default: DIR].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Size of each picture, WxH.
    #[arg(long, default_value = "900x600", value_parser = sph_viewer::parse_size)]
    pub size: (u32, u32),
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(230, 115, 0);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const GREY: RGBColor = RGBColor(90, 90, 90);

/// The surge front Z = x/a against T = t √(2g/a), and Martin & Moyce's.
fn front_chart(run: &RunSummary) -> Chart<'static> {
    let a = run.column_width();
    Chart {
        title: "Dam-break surge front",
        x_label: "T = t √(2g/a)",
        y_label: "Z = front_x / a",
        series: vec![
            Series {
                label: format!("{} (a = {a:.4} m)", run.scene),
                points: run.front(),
                mark: Mark::Line,
                color: BLUE,
            },
            Series {
                label: "Martin & Moyce (1952)".into(),
                points: MARTIN_MOYCE_FRONT.to_vec(),
                mark: Mark::Dots(4),
                color: ORANGE,
            },
        ],
        legend: SeriesLabelPosition::UpperLeft,
    }
}

/// Each particle's pressure against its depth, and ρ0·g·depth.
fn pressure_chart(run: &RunSummary, frame: usize, points: Vec<(f64, f64)>) -> Chart<'static> {
    let deepest = points.iter().map(|p| p.0).fold(0.0, f64::max);
    let k = run.rest_density * run.gravity;
    Chart {
        title: "Pressure against depth",
        x_label: "depth below the surface [m]",
        y_label: "pressure [Pa]",
        series: vec![
            Series {
                label: format!("{}, frame {frame}: particles", run.scene),
                points,
                mark: Mark::Dots(1),
                color: BLUE,
            },
            Series {
                label: format!(
                    "ρ0·g·depth ({} kg/m³ · {:.2} m/s²)",
                    run.rest_density, run.gravity
                ),
                points: vec![(0.0, 0.0), (deepest, k * deepest)],
                mark: Mark::Line,
                color: ORANGE,
            },
        ],
        legend: SeriesLabelPosition::UpperLeft,
    }
}

/// Kinetic, potential + internal, and total energy over time.
fn energy_chart(run: &RunSummary) -> Chart<'static> {
    let [kinetic, rest, total] = run.energies();
    let series = [
        ("kinetic", kinetic, BLUE),
        ("potential + internal", rest, GREEN),
        ("total", total, GREY),
    ]
    .into_iter()
    .map(|(label, points, color)| Series {
        label: label.into(),
        points,
        mark: Mark::Line,
        color,
    })
    .collect();
    Chart {
        title: "Energy",
        x_label: "t [s]",
        y_label: "energy [J]",
        series,
        legend: SeriesLabelPosition::MiddleRight,
    }
}

fn write(chart: &Chart, out: &Path, name: &str, size: (u32, u32)) -> Result<()> {
    let path = out.join(name);
    chart.write_png(&path, size)?;
    crate::say!("  wrote {}", path.display());
    Ok(())
}

pub fn plot(args: PlotArgs) -> Result<()> {
    let run = RunSummary::read(&args.dir)?;
    let out = args.out.clone().unwrap_or_else(|| args.dir.clone());
    anyhow::ensure!(
        out.is_dir(),
        "cannot write the plots: the folder {} does not exist",
        out.display()
    );
    crate::sweep::stale_temporaries(&out)?;
    crate::say!(
        "sph plot: {} ({} frames) from {}",
        run.scene,
        run.frames.len(),
        args.dir.display()
    );
    write(&front_chart(&run), &out, PLOT_NAMES[0], args.size)?;
    match run.pressure_profile()? {
        Some(profile) => write(
            &pressure_chart(&run, profile.frame, profile.points),
            &out,
            PLOT_NAMES[1],
            args.size,
        )?,
        None => crate::warn!(
            "note: no pressure plot: the run's {} frames hold no pressure",
            run.particle_format
        ),
    }
    write(&energy_chart(&run), &out, PLOT_NAMES[2], args.size)
}
