//! `sph plot DIR`: the validations of a run as PNG charts, from its summary.json and its last
//! particle frame: the surge front against Martin & Moyce's (1952) experiment
//! (`plot_front.png`), the pressure against ρ0·g·depth (`plot_pressure.png`, for a resting
//! pool), the energies over time (`plot_energy.png`) and, for a scene with mesh obstacles, the
//! force of the fluid on each over time (`plot_force.png`).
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
use sph_core::experiments::MARTIN_MOYCE_FRONT;
use std::path::{Path, PathBuf};

/// The files `sph plot` writes, in its run folder by default (a later `sph run` into the
/// folder removes them with the run's other files).
pub const PLOT_NAMES: [&str; 4] = [
    "plot_front.png",
    "plot_pressure.png",
    "plot_energy.png",
    "plot_force.png",
];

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

/// Past the last point of Martin & Moyce's table (T = 3.33) the chart shows this much more,
/// so that the comparison is not squeezed by the rest of the run (the front reaches the far
/// wall at T ≈ 6 in the default tank).
const FRONT_T_MAX: f64 = 4.0;

/// The surge front Z = x/a against T = t √(2g/a) up to [`FRONT_T_MAX`], and Martin & Moyce's.
fn front_chart(run: &RunSummary) -> Chart<'static> {
    let a = run.column_width();
    let points = run
        .front()
        .into_iter()
        .filter(|p| p.0 <= FRONT_T_MAX)
        .collect();
    Chart {
        title: "Dam-break surge front",
        x_label: "T = t √(2g/a)",
        y_label: "Z = front_x / a",
        series: vec![
            Series {
                label: format!("{} (a = {a:.4} m)", run.scene),
                points,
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

/// The mean pressure of each layer one spacing deep: (its mean depth, its mean pressure).
fn layer_means(points: &[(f64, f64)], spacing: f64) -> Vec<(f64, f64)> {
    let mut layers: std::collections::BTreeMap<i64, (f64, f64, u32)> = Default::default();
    for &(d, p) in points {
        let e = layers.entry((d / spacing).floor() as i64).or_default();
        *e = (e.0 + d, e.1 + p, e.2 + 1);
    }
    layers
        .into_values()
        .map(|(d, p, n)| (d / n as f64, p / n as f64))
        .collect()
}

/// Each particle's pressure against its depth, and ρ0·g·depth.
fn pressure_chart(run: &RunSummary, frame: usize, points: Vec<(f64, f64)>) -> Chart<'static> {
    let deepest = points.iter().map(|p| p.0).fold(0.0, f64::max);
    let layers = layer_means(&points, run.spacing);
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
                label: format!("mean of each layer {:.4} m deep", run.spacing),
                points: layers,
                mark: Mark::Line,
                color: GREEN,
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

/// The force of the fluid on each obstacle (pressure and friction), x, y and z, over time;
/// `None` without obstacles.
fn force_chart(run: &RunSummary) -> Option<Chart<'static>> {
    let forces = run.forces();
    if forces.is_empty() {
        return None;
    }
    let colors = [BLUE, GREEN, ORANGE];
    let series = forces
        .into_iter()
        .enumerate()
        .flat_map(|(k, axes)| {
            axes.into_iter()
                .zip(["x", "y", "z"])
                .zip(colors)
                .map(move |((points, axis), color)| Series {
                    label: format!("obstacle {k}: F_{axis}"),
                    points,
                    mark: Mark::Line,
                    // Later obstacles in grey: the first is the one a scene is about.
                    color: if k == 0 { color } else { GREY },
                })
        })
        .collect();
    Some(Chart {
        title: "Force of the fluid on the obstacles",
        x_label: "t [s]",
        y_label: "force [N]",
        series,
        legend: SeriesLabelPosition::UpperLeft,
    })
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
    write(&energy_chart(&run), &out, PLOT_NAMES[2], args.size)?;
    if let Some(chart) = force_chart(&run) {
        write(&chart, &out, PLOT_NAMES[3], args.size)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::layer_means;

    #[test]
    fn layers_average_depth_and_pressure_within_each_spacing() {
        let points = [(0.001, 10.0), (0.004, 30.0), (0.012, 100.0), (0.0051, 50.0)];
        let m = layer_means(&points, 0.005);
        assert_eq!(m.len(), 3);
        assert!((m[0].0 - 0.0025).abs() < 1e-12 && m[0].1 == 20.0, "{m:?}");
        assert_eq!(m[1], (0.0051, 50.0));
        assert_eq!(m[2], (0.012, 100.0));
    }
}
