//! One chart as a PNG: lines and point clouds on linear axes, with a title, axis labels and a
//! legend, drawn by plotters into a pixel buffer and encoded with png, written atomically.
//! Text is drawn with the font shipped in `crates/sph-cli/fonts/` (no system font is used).

use anyhow::{anyhow, Context, Result};
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;

/// DejaVu Sans, cut to the characters of the labels (`fonts/LICENSE`).
static FONT: &[u8] = include_bytes!("../../fonts/DejaVuSans-subset.ttf");

/// The font family the charts name.
const FAMILY: &str = "sans-serif";

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// A line through the points in order.
    Line,
    /// A dot at each point, of this radius \[px\].
    Dots(u32),
}

/// One series of a chart.
pub struct Series {
    /// Its legend entry.
    pub label: String,
    /// (x, y) in the axes' units.
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    pub color: RGBColor,
}

/// A chart: its title, the axes' labels, the series drawn in order.
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
    /// Where the legend stands (where it hides the least).
    pub legend: SeriesLabelPosition,
}

/// The range of `values` with 4% of room on each side (a unit around a single value).
fn padded(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return 0.0..1.0;
    }
    let pad = if hi > lo {
        0.04 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    lo - pad..hi + pad
}

impl Chart<'_> {
    /// Draws the chart into an RGB buffer of `size` pixels.
    fn draw(&self, buf: &mut [u8], size: (u32, u32)) -> Result<()> {
        let fail = |e: &dyn std::fmt::Display| anyhow!("cannot draw the chart: {e}");
        register_font(FAMILY, FontStyle::Normal, FONT)
            .map_err(|_| anyhow!("the font shipped in fonts/ is not a font"))?;
        let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let points = || self.series.iter().flat_map(|s| s.points.iter());
        let (xs, ys) = (padded(points().map(|p| p.0)), padded(points().map(|p| p.1)));
        let mut chart = ChartBuilder::on(&root)
            .caption(self.title, (FAMILY, 20))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(xs, ys)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .draw()
            .map_err(|e| fail(&e))?;
        for s in &self.series {
            let color = s.color;
            let drawn = match s.mark {
                Mark::Line => chart.draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(2),
                )),
                Mark::Dots(r) => chart.draw_series(
                    s.points
                        .iter()
                        .map(move |&p| Circle::new(p, r, color.filled())),
                ),
            }
            .map_err(|e| fail(&e))?;
            drawn.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        }
        chart
            .configure_series_labels()
            .position(self.legend.clone())
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FAMILY, 14))
            .draw()
            .map_err(|e| fail(&e))?;
        root.present().map_err(|e| fail(&e))?;
        Ok(())
    }

    /// Draws the chart at `size` pixels and writes it to `path` as an RGB PNG, atomically.
    pub fn write_png(&self, path: &Path, size: (u32, u32)) -> Result<()> {
        let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
        self.draw(&mut buf, size)?;
        sph_core::io::atomic_write(path, |w| {
            let mut e = png::Encoder::new(w, size.0, size.1);
            e.set_color(png::ColorType::Rgb);
            e.set_depth(png::BitDepth::Eight);
            let mut writer = e.write_header().map_err(std::io::Error::other)?;
            writer
                .write_image_data(&buf)
                .map_err(std::io::Error::other)?;
            writer.finish().map_err(std::io::Error::other)
        })
        .with_context(|| format!("cannot write the plot {}", path.display()))
    }
}
