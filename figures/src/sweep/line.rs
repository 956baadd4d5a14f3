//! A sweep over one parameter: every run a marker, the line through the finished runs' means.

use super::{HEIGHT, SweepFigure, SweepPoint, axis_format, count, on_axis};
use crate::chart::{self, Axes, DrawError};
use crate::error::FigureError;
use crate::raster::FIGURE_WIDTH;
use crate::scale::Extent;
use crate::style::{self, px};
use plotters::prelude::*;

const X_TICKS: usize = 10;
const Y_TICKS: usize = 6;
/// Marker radius, in output pixels.
const MARKER: i32 = 5;

/// Renders a line figure to SVG.
pub(super) fn render_svg(fig: &SweepFigure) -> Result<String, FigureError> {
    let title = fig.title.as_str();
    let err = |e: DrawError| FigureError::draw(title, e);
    let drawn: Vec<&SweepPoint> = fig
        .points
        .iter()
        .filter(|p| on_axis(&fig.x.scale, p.x) && p.value.is_finite())
        .collect();
    let no_data = || FigureError::NoData {
        title: title.to_owned(),
    };
    let x = match fig.x.scale {
        super::AxisScale::Numeric => Extent::of(drawn.iter().map(|p| p.x))
            .ok_or_else(no_data)?
            .checked(title, "x")?
            .widened()
            .padded(0.05),
        super::AxisScale::Categorical(ref names) => Extent {
            min: -0.5,
            max: names.len().max(1) as f64 - 0.5,
        },
    };
    let y = Extent::of(drawn.iter().map(|p| p.value))
        .ok_or_else(no_data)?
        .checked(title, "y")?
        .widened()
        .padded(0.06);
    let means = finished_means(&drawn);
    let shared = most_per_x(&drawn);
    let caption = caption(shared, fig.points.len() - drawn.len());
    let reasons = super::stop_reasons(&fig.points);

    let mut svg = String::new();
    {
        let size = (FIGURE_WIDTH * style::SS, HEIGHT * style::SS);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let body = chart::title_band(&root, title).map_err(err)?;
        let mut builder = chart::builder(&body, 6);
        if !caption.is_empty() {
            builder.caption(&caption, style::text(21.0));
        }
        let (x_ticks, x_format) = axis_format(&fig.x.scale, x, X_TICKS);
        let (y_ticks, y_format) = axis_format(&super::AxisScale::Numeric, y, Y_TICKS);
        let axes = Axes {
            x,
            y,
            ticks: (x_ticks, y_ticks),
            labels: (&fig.x.label, &fig.value_label),
        };
        let mut chart =
            chart::build_with(builder, &axes, 4, (&*x_format, &*y_format)).map_err(err)?;

        let finished_style = style::stroke(crate::LineStyle::solid(0));
        if means.len() > 1 {
            chart
                .draw_series(LineSeries::new(means.iter().copied(), finished_style))
                .map_err(err)?;
        }
        let finished: Vec<(f64, f64)> = drawn
            .iter()
            .filter(|p| p.stop.is_none())
            .map(|p| (p.x, p.value))
            .collect();
        if !finished.is_empty() {
            let fill = finished_style.color.filled();
            chart
                .draw_series(finished.iter().map(|&c| Circle::new(c, px(MARKER), fill)))
                .map_err(err)?
                .label(format!(
                    "finished ({})",
                    count(finished.len(), "run", "runs")
                ))
                .legend(move |c| Circle::new(c, px(MARKER), fill));
        }
        if shared > 1 && means.len() > 1 {
            chart::legend_entry(
                &mut chart,
                "mean of the finished runs at each x",
                finished_style,
                crate::Dash::Solid,
            )
            .map_err(err)?;
        }
        for &(reason, colour) in &reasons {
            let stopped: Vec<(f64, f64)> = drawn
                .iter()
                .filter(|p| p.stop.as_deref() == Some(reason))
                .map(|p| (p.x, p.value))
                .collect();
            let total = fig
                .points
                .iter()
                .filter(|p| p.stop.as_deref() == Some(reason))
                .count();
            let fill = colour.filled();
            chart
                .draw_series(
                    stopped
                        .iter()
                        .map(|&c| TriangleMarker::new(c, px(MARKER + 2), fill)),
                )
                .map_err(err)?
                .label(format!("{reason} ({})", count(total, "run", "runs")))
                .legend(move |c| TriangleMarker::new(c, px(MARKER + 2), fill));
        }
        let marks = drawn
            .iter()
            .map(|p| (p.x, p.value))
            .chain(means.iter().copied());
        chart::draw_legend_at(&mut chart, emptiest_corner(marks, x, y)).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(crate::raster::downscale_header(svg))
}

/// The corner of the plot with the fewest of `marks` in its quarter (upper right first of
/// equals), for the legend.
fn emptiest_corner(
    marks: impl Iterator<Item = (f64, f64)>,
    x: Extent,
    y: Extent,
) -> SeriesLabelPosition {
    // Upper right, upper left, lower right, lower left.
    let mut counts = [0_usize; 4];
    for (px, py) in marks {
        let left = usize::from(px < x.centre());
        let lower = usize::from(py < y.centre());
        counts[2 * lower + left] += 1;
    }
    match (0..4).min_by_key(|&k| counts[k]) {
        Some(1) => SeriesLabelPosition::UpperLeft,
        Some(2) => SeriesLabelPosition::LowerRight,
        Some(3) => SeriesLabelPosition::LowerLeft,
        _ => SeriesLabelPosition::UpperRight,
    }
}

/// `(x, mean)` of the finished runs at each x, in x order.
fn finished_means(points: &[&SweepPoint]) -> Vec<(f64, f64)> {
    let mut sums: Vec<(f64, f64, usize)> = Vec::new();
    for p in points.iter().filter(|p| p.stop.is_none()) {
        match sums.iter_mut().find(|(x, _, _)| *x == p.x) {
            Some(entry) => {
                entry.1 += p.value;
                entry.2 += 1;
            }
            None => sums.push((p.x, p.value, 1)),
        }
    }
    sums.sort_by(|a, b| a.0.total_cmp(&b.0));
    sums.into_iter()
        .map(|(x, sum, n)| (x, sum / n as f64))
        .collect()
}

/// The most runs drawn at one x.
fn most_per_x(points: &[&SweepPoint]) -> usize {
    let mut xs: Vec<f64> = points.iter().map(|p| p.x).collect();
    xs.sort_by(f64::total_cmp);
    xs.chunk_by(|a, b| a == b)
        .map(<[f64]>::len)
        .max()
        .unwrap_or(0)
}

/// What the plot does not show at a glance: runs sharing an x, runs without a value.
fn caption(shared: usize, without_value: usize) -> String {
    let mut parts = Vec::new();
    if shared > 1 {
        parts.push(format!(
            "up to {shared} runs per x (other parameters varied); line: mean of the finished runs"
        ));
    }
    if without_value > 0 {
        parts.push(format!(
            "{} without a value not drawn",
            count(without_value, "run", "runs")
        ));
    }
    parts.join("; ")
}
