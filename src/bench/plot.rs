//! The benchmark's pictures (PNG, `plotters`): error against frame time with the Pareto front
//! marked, and log-log scaling curves with their fitted exponents.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::path_tracing::PathTracingFront;
use super::scaling::ScalingSeries;
use super::sweep::{SweepRow, pareto_front};
use crate::error::{Error, Result};
use crate::reference::ReferenceOutput;

/// Where the labels' TrueType font is looked for (Debian's fonts-dejavu-core) unless
/// `VOXGI_FONT` names one.
const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const FONT_NAME: &str = "sans-serif";

/// Registers the labels' font once; plots without one would have no text.
fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let path = std::env::var("VOXGI_FONT").unwrap_or_else(|_| DEFAULT_FONT.into());
            let bytes = std::fs::read(&path).map_err(|e| {
                format!("{path}: {e} (plots need a TrueType font: install fonts-dejavu-core or set VOXGI_FONT)")
            })?;
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font(FONT_NAME, FontStyle::Normal, bytes)
                .map_err(|_| format!("{path}: not a TrueType font"))
        })
        .clone()
        .map_err(Error::InvalidArgument)
}

fn plot_error(file: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io { file: file.to_owned(), source: std::io::Error::other(e.to_string()) }
}

/// A range from `values` padded by a tenth on a log scale (all values positive).
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return 0.1..10.0;
    }
    let pad = (hi / lo).powf(0.1).max(1.2);
    (lo / pad)..(hi * pad)
}

/// Three panels, one point per setting, the Pareto front joined and its points labelled: AO and
/// indirect FLIP against the time of a frame whose lights are unchanged (what a moving camera
/// pays), and indirect FLIP against a frame whose lights changed (every pass); with `paths`, the
/// reference's renders of the same output joined, labelled by their directions per pixel.
pub fn error_against_time(
    file: &Path,
    title: &str,
    rows: &[SweepRow],
    paths: &[PathTracingFront],
    time_label: &str,
) -> Result<()> {
    register_font()?;
    let root = BitMapBackend::new(file, (1800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(file, e))?;
    let root = root.titled(title, (FONT_NAME, 22)).map_err(|e| plot_error(file, e))?;
    let panels = root.split_evenly((1, 3));
    type Axis = fn(&SweepRow) -> (f64, f64);
    let outputs: [(&str, &str, Axis, ReferenceOutput); 3] = [
        ("AO, lights unchanged", "frame", |r| (r.steady_ms, r.ao.flip), ReferenceOutput::Ao),
        ("indirect diffuse, lights unchanged", "frame", |r| (r.steady_ms, r.indirect.flip), ReferenceOutput::Indirect),
        (
            "indirect diffuse, lights changed",
            "frame with light views, injection, filter",
            |r| (r.frame_ms, r.indirect.flip),
            ReferenceOutput::Indirect,
        ),
    ];
    // AO with distance falloff is another quantity than the other rows' AO: not in the AO panel.
    let binary_ao: Vec<SweepRow> = rows.iter().filter(|r| !r.setting.ao_falloff).cloned().collect();
    for (i, (panel, (name, frame, axis, output))) in panels.iter().zip(outputs).enumerate() {
        let rows = if i == 0 { &binary_ao[..] } else { rows };
        let points: Vec<(f64, f64)> = rows.iter().map(axis).collect();
        let path = paths.iter().find(|p| p.output == output);
        panel_error_against_time(file, panel, name, rows, &points, path, &format!("{frame} ms, {time_label}"))?;
    }
    root.present().map_err(|e| plot_error(file, e))
}

fn panel_error_against_time(
    file: &Path,
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    name: &str,
    rows: &[SweepRow],
    points: &[(f64, f64)],
    path: Option<&PathTracingFront>,
    time_label: &str,
) -> Result<()> {
    let path_points = path.map(PathTracingFront::flip_against_milliseconds).unwrap_or_default();
    let x_range = log_range(points.iter().chain(&path_points).map(|p| p.0));
    let y_max = points.iter().chain(&path_points).map(|p| p.1).fold(0.0f64, f64::max) * 1.15 + 1e-3;
    let mut chart = ChartBuilder::on(area)
        .caption(name, (FONT_NAME, 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(x_range.log_scale(), 0.0..y_max)
        .map_err(|e| plot_error(file, e))?;
    chart
        .configure_mesh()
        .x_desc(time_label)
        .x_labels(6)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_desc("mean FLIP against the reference (lower is better)")
        .label_style((FONT_NAME, 13))
        .draw()
        .map_err(|e| plot_error(file, e))?;
    chart
        .draw_series(points.iter().map(|&p| Circle::new(p, 4, BLUE.mix(0.6).filled())))
        .map_err(|e| plot_error(file, e))?;
    let front = pareto_front(points);
    let front_points: Vec<(f64, f64)> = front.iter().map(|&i| points[i]).collect();
    chart
        .draw_series(LineSeries::new(front_points.iter().copied(), RED.stroke_width(2)))
        .map_err(|e| plot_error(file, e))?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], RED.stroke_width(2)));
    chart
        .draw_series(front.iter().map(|&i| {
            EmptyElement::at(points[i])
                + Circle::new((0, 0), 5, RED.filled())
                + Text::new(rows[i].setting.label.clone(), (6, -14), (FONT_NAME, 12))
        }))
        .map_err(|e| plot_error(file, e))?;
    if let Some(path) = path {
        let green = RGBColor(0, 140, 60);
        chart
            .draw_series(LineSeries::new(path_points.iter().copied(), green.stroke_width(2)))
            .map_err(|e| plot_error(file, e))?
            .label("CPU path tracing (directions per pixel)")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], green.stroke_width(2)));
        chart
            .draw_series(path.points.iter().zip(&path_points).map(|(p, &at)| {
                EmptyElement::at(at)
                    + Circle::new((0, 0), 4, green.filled())
                    + Text::new(p.samples.to_string(), (6, 4), (FONT_NAME, 12))
            }))
            .map_err(|e| plot_error(file, e))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT_NAME, 13))
        .draw()
        .map_err(|e| plot_error(file, e))
}

/// Log-log panels of each series (time or memory against a size), with the fitted line and its
/// exponent in the legend.
pub fn scaling(file: &Path, title: &str, series: &[ScalingSeries]) -> Result<()> {
    register_font()?;
    let root = BitMapBackend::new(file, (700 * series.len().max(1) as u32, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(file, e))?;
    let root = root.titled(title, (FONT_NAME, 22)).map_err(|e| plot_error(file, e))?;
    let panels = root.split_evenly((1, series.len().max(1)));
    for (area, series) in panels.iter().zip(series) {
        let x_range = log_range(series.xs.iter().copied());
        let y_range = log_range(series.curves.iter().flat_map(|c| c.values.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .caption(&series.title, (FONT_NAME, 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x_range.log_scale(), y_range.log_scale())
            .map_err(|e| plot_error(file, e))?;
        chart
            .configure_mesh()
            .x_desc(&series.x_label)
            .y_desc(&series.y_label)
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| if *v >= 10.0 { format!("{v:.0}") } else { format!("{v:.2}") })
            .label_style((FONT_NAME, 13))
            .draw()
            .map_err(|e| plot_error(file, e))?;
        for (index, curve) in series.curves.iter().enumerate() {
            let colour = Palette99::pick(index).to_rgba();
            let points: Vec<(f64, f64)> =
                series.xs.iter().copied().zip(curve.values.iter().copied()).filter(|p| p.1 > 0.0).collect();
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                .map_err(|e| plot_error(file, e))?;
            let label = match curve.exponent {
                Some(k) => format!("{} (fit: ∝ n^{k:.2})", curve.name),
                None => curve.name.clone(),
            };
            chart
                .draw_series(LineSeries::new(points.iter().copied(), colour.stroke_width(2)))
                .map_err(|e| plot_error(file, e))?
                .label(label)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT_NAME, 13))
            .draw()
            .map_err(|e| plot_error(file, e))?;
    }
    root.present().map_err(|e| plot_error(file, e))
}
