//! Pose figures: planar geometry drawn with equal scales on both axes.

use crate::chart::{self, Axes, Chart, DrawError, draw_run};
use crate::error::FigureError;
use crate::model::{PoseFigure, Shape2d, ShapeKind};
use crate::raster::FIGURE_WIDTH;
use crate::scale::{Extent, finite_runs};
use crate::style::px;
use crate::{font, style};
use plotters::prelude::*;

/// Height of a pose figure, in pixels.
pub(crate) const POSE_HEIGHT: u32 = 800;
/// Fraction of the larger data span added as a margin on every side.
const MARGIN: f64 = 0.08;
/// Segments of a drawn circle.
const CIRCLE_SEGMENTS: usize = 256;
const TICKS: usize = 10;
/// Space above the plot, in output pixels.
const MARGIN_TOP: i32 = 10;

/// Renders the figure to an SVG document.
pub(crate) fn render_svg(fig: &PoseFigure) -> Result<String, FigureError> {
    font::ensure_registered()?;
    let title = fig.title.as_str();
    let outlines: Vec<(&Shape2d, Vec<(f64, f64)>)> =
        fig.shapes.iter().map(|s| (s, outline(&s.kind))).collect();
    let no_data = || FigureError::NoData {
        title: title.to_owned(),
    };
    let all = || {
        outlines
            .iter()
            .flat_map(|(_, pts)| pts)
            .filter(|p| finite(**p))
    };
    let x = Extent::of(all().map(|p| p.0))
        .ok_or_else(no_data)?
        .checked(title, "x")?;
    let y = Extent::of(all().map(|p| p.1))
        .ok_or_else(no_data)?
        .checked(title, "y")?;
    let (x, y) = (x.widened(), y.widened());
    // One absolute margin on both axes, so equal scales stay equal.
    let margin = x.span().max(y.span()) * MARGIN;
    let (x, y) = (x.padded(margin / x.span()), y.padded(margin / y.span()));

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(
            &mut svg,
            (FIGURE_WIDTH * style::SS, POSE_HEIGHT * style::SS),
        )
        .into_drawing_area();
        let err = |e: DrawError| FigureError::draw(title, e);
        let body = chart::title_band(&root, title).map_err(err)?;

        // Measure the plotting area with a placeholder range, then widen the data range of the
        // narrower axis so that one metre is the same number of pixels on both axes.
        let (pw, ph) = chart::builder(&body, MARGIN_TOP)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(err)?
            .plotting_area()
            .dim_in_pixel();
        let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
        let metres_per_px = (x.span() / pw).max(y.span() / ph);
        let (x, y) = (
            x.grown_to(metres_per_px * pw),
            y.grown_to(metres_per_px * ph),
        );

        let axes = Axes {
            x,
            y,
            ticks: (TICKS, TICKS),
            labels: (&fig.x_label, &fig.y_label),
        };
        let mut chart = chart::build(chart::builder(&body, MARGIN_TOP), &axes, 2).map_err(err)?;

        let head = x.span().max(y.span()) * 0.03;
        let mut legend = false;
        for (shape, points) in &outlines {
            let stroke = style::stroke(shape.style);
            match &shape.kind {
                ShapeKind::Points { .. } => {
                    chart
                        .draw_series(
                            points
                                .iter()
                                .filter(|p| finite(**p))
                                .map(|p| Circle::new(*p, px(5), stroke.filled())),
                        )
                        .map_err(err)?;
                }
                ShapeKind::Arrow { from, to } => {
                    if finite(*from) && finite(*to) {
                        draw_arrow(&mut chart, *from, *to, head, shape, stroke).map_err(err)?;
                    }
                }
                ShapeKind::Polyline { .. } | ShapeKind::Circle { .. } => {
                    for run in finite_runs(points) {
                        draw_run(&mut chart, run, shape.style, stroke).map_err(err)?;
                    }
                }
            }
            if let Some(label) = shape.label.as_deref().filter(|l| !l.is_empty()) {
                legend = true;
                chart::legend_entry(&mut chart, label, stroke, shape.style.dash).map_err(err)?;
            }
        }
        if legend {
            chart::draw_legend(&mut chart).map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(crate::raster::downscale_header(svg))
}

fn finite((x, y): (f64, f64)) -> bool {
    x.is_finite() && y.is_finite()
}

/// The points a shape is drawn through (and that its bounds are taken from).
fn outline(kind: &ShapeKind) -> Vec<(f64, f64)> {
    match kind {
        ShapeKind::Polyline { points, closed } => {
            let mut pts = points.clone();
            if *closed && points.len() > 2 {
                pts.push(points[0]);
            }
            pts
        }
        ShapeKind::Circle { centre, radius } => {
            let r = radius.abs();
            if !(finite(*centre) && r.is_finite()) {
                return Vec::new();
            }
            (0..=CIRCLE_SEGMENTS)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / CIRCLE_SEGMENTS as f64;
                    (centre.0 + r * a.cos(), centre.1 + r * a.sin())
                })
                .collect()
        }
        ShapeKind::Arrow { from, to } => vec![*from, *to],
        ShapeKind::Points { points } => points.clone(),
    }
}

/// A shaft from `from` to the base of a filled arrowhead of length `head` ending at `to`.
fn draw_arrow(
    chart: &mut Chart<'_, '_>,
    from: (f64, f64),
    to: (f64, f64),
    head: f64,
    shape: &Shape2d,
    stroke: ShapeStyle,
) -> Result<(), DrawError> {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let len = dx.hypot(dy);
    if !(len.is_finite() && len > 0.0) {
        chart.draw_series(std::iter::once(Circle::new(to, px(4), stroke.filled())))?;
        return Ok(());
    }
    let head = head.min(0.4 * len);
    let (ux, uy) = (dx / len, dy / len);
    let base = (to.0 - ux * head, to.1 - uy * head);
    let half = head * 0.45;
    let left = (base.0 - uy * half, base.1 + ux * half);
    let right = (base.0 + uy * half, base.1 - ux * half);
    draw_run(chart, vec![from, base], shape.style, stroke)?;
    chart.draw_series(std::iter::once(Polygon::new(
        vec![to, left, right],
        stroke.filled(),
    )))?;
    Ok(())
}
