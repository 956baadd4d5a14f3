//! Pose figures: planar geometry drawn with equal scales on both axes.

use crate::error::FigureError;
use crate::model::{PoseFigure, Shape2d, ShapeKind};
use crate::raster::FIGURE_WIDTH;
use crate::scale::{Extent, finite_runs, tick_formatter};
use crate::style::px;
use crate::time::{Chart, TITLE_BAND, draw_run, legend_sample};
use crate::{font, style};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Height of a pose figure, in pixels.
pub(crate) const POSE_HEIGHT: u32 = 800;
/// Fraction of the larger data span added as a margin on every side.
const MARGIN: f64 = 0.08;
/// Segments of a drawn circle.
const CIRCLE_SEGMENTS: usize = 256;
const TICKS: usize = 10;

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
        let err = |e: DrawingAreaErrorKind<_>| FigureError::draw(title, e);
        root.fill(&WHITE).map_err(err)?;
        let (band, body) = root.split_vertically(TITLE_BAND * style::SS);
        if !title.is_empty() {
            band.draw_text(
                title,
                &style::bold_text(36.0).pos(Pos::new(HPos::Center, VPos::Center)),
                (px(i32::try_from(FIGURE_WIDTH / 2).unwrap_or(0)), px(32)),
            )
            .map_err(err)?;
        }

        // Measure the plotting area with a placeholder range, then widen the data range of the
        // narrower axis so that one metre is the same number of pixels on both axes.
        let (pw, ph) = builder(&body)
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

        let mut chart = builder(&body)
            .build_cartesian_2d(x.min..x.max, y.min..y.max)
            .map_err(err)?;
        let x_format = tick_formatter(x, TICKS);
        let y_format = tick_formatter(y, TICKS);
        chart
            .configure_mesh()
            .x_labels(TICKS)
            .y_labels(TICKS)
            .x_label_formatter(&x_format)
            .y_label_formatter(&y_format)
            .x_desc(fig.x_label.as_str())
            .y_desc(fig.y_label.as_str())
            .label_style(style::text(20.0))
            .axis_desc_style(style::text(23.0))
            .max_light_lines(2)
            .bold_line_style(style::GRID_BOLD.stroke_width(style::SS))
            .light_line_style(style::GRID_LIGHT.stroke_width(style::SS))
            .axis_style(style::INK.stroke_width(style::SS))
            .set_all_tick_mark_size(px(5))
            .draw()
            .map_err(err)?;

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
                let dash = shape.style.dash;
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(err)?
                    .label(label)
                    .legend(move |c| legend_sample(c, stroke, dash));
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .margin(px(10))
                .legend_area_size(px(44))
                .label_font(style::text(19.0))
                .background_style(WHITE.mix(0.88))
                .border_style(style::GRID_BOLD.stroke_width(style::SS))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(crate::raster::downscale_header(svg))
}

fn builder<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_left(px(12))
        .margin_right(px(32))
        .margin_top(px(10))
        .margin_bottom(px(6))
        .x_label_area_size(px(64))
        .y_label_area_size(px(112));
    builder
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
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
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
