//! Time-series figures: panels stacked vertically over a shared x range.

use crate::error::FigureError;
use crate::model::{Dash, LineStyle, Panel, TimeFigure};
use crate::raster::FIGURE_WIDTH;
use crate::scale::{Extent, finite_runs, tick_formatter};
use crate::style::px;
use crate::{font, style};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Height of the figure title band, in output pixels.
pub(crate) const TITLE_BAND: u32 = 60;
/// Height of one panel, in pixels.
const PANEL_HEIGHT: u32 = 330;
/// The minimum figure height, in pixels.
const MIN_HEIGHT: u32 = 800;
/// The largest figure height, in pixels: more panels than fit get shorter panels.
const MAX_HEIGHT: u32 = 4000;
/// The most panels a figure may have.
pub(crate) const MAX_PANELS: usize = 24;

const X_TICKS: usize = 10;
const Y_TICKS: usize = 6;

/// The figure height for `panels` panels.
pub(crate) fn figure_height(panels: usize) -> u32 {
    let panels = u32::try_from(panels).unwrap_or(u32::MAX);
    TITLE_BAND
        .saturating_add(PANEL_HEIGHT.saturating_mul(panels))
        .clamp(MIN_HEIGHT, MAX_HEIGHT)
}

/// Renders the figure to an SVG document.
pub(crate) fn render_svg(fig: &TimeFigure) -> Result<String, FigureError> {
    font::ensure_registered()?;
    let title = fig.title.as_str();
    if fig.panels.is_empty() {
        return Err(FigureError::NoPanels {
            title: title.to_owned(),
        });
    }
    if fig.panels.len() > MAX_PANELS {
        return Err(FigureError::TooManyPanels {
            title: title.to_owned(),
            count: fig.panels.len(),
            max: MAX_PANELS,
        });
    }
    let x = Extent::of(
        fig.panels
            .iter()
            .flat_map(|p| &p.series)
            .flat_map(|s| &s.points)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|p| p.0),
    )
    .ok_or_else(|| FigureError::NoData {
        title: title.to_owned(),
    })?
    .checked(title, "x")?
    .widened();

    let size = (
        FIGURE_WIDTH * style::SS,
        figure_height(fig.panels.len()) * style::SS,
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| FigureError::draw(title, e))?;
        let (band, body) = root.split_vertically(TITLE_BAND * style::SS);
        if !title.is_empty() {
            band.draw_text(
                title,
                &style::bold_text(36.0).pos(Pos::new(HPos::Center, VPos::Center)),
                (px(i32::try_from(FIGURE_WIDTH / 2).unwrap_or(0)), px(32)),
            )
            .map_err(|e| FigureError::draw(title, e))?;
        }
        for (panel, area) in fig
            .panels
            .iter()
            .zip(body.split_evenly((fig.panels.len(), 1)))
        {
            draw_panel(&area, panel, x, title)?;
        }
        root.present().map_err(|e| FigureError::draw(title, e))?;
    }
    Ok(crate::raster::downscale_header(svg))
}

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    panel: &Panel,
    x: Extent,
    title: &str,
) -> Result<(), FigureError> {
    let err = |e: DrawingAreaErrorKind<_>| FigureError::draw(title, e);
    let references: Vec<(&str, f64)> = panel
        .reference_lines
        .iter()
        .filter(|(_, v)| v.is_finite())
        .map(|(label, v)| (label.as_str(), *v))
        .collect();
    let data_y = Extent::of(
        panel
            .series
            .iter()
            .flat_map(|s| &s.points)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|p| p.1),
    );
    let y = match (data_y, Extent::of(references.iter().map(|r| r.1))) {
        (Some(d), Some(r)) => d.union(r),
        (Some(e), None) | (None, Some(e)) => e,
        (None, None) => Extent { min: 0.0, max: 1.0 },
    }
    .checked(title, "y")?
    .widened()
    .padded(0.06);

    let mut builder = ChartBuilder::on(area);
    builder
        .margin_left(px(12))
        .margin_right(px(32))
        .margin_top(px(6))
        .margin_bottom(px(6))
        .x_label_area_size(px(64))
        .y_label_area_size(px(112));
    if !panel.title.is_empty() {
        builder.caption(&panel.title, style::bold_text(26.0));
    }
    let mut chart = builder
        .build_cartesian_2d(x.min..x.max, y.min..y.max)
        .map_err(err)?;

    let x_format = tick_formatter(x, X_TICKS);
    let y_format = tick_formatter(y, Y_TICKS);
    chart
        .configure_mesh()
        .x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(style::text(20.0))
        .axis_desc_style(style::text(23.0))
        .max_light_lines(4)
        .bold_line_style(style::GRID_BOLD.stroke_width(style::SS))
        .light_line_style(style::GRID_LIGHT.stroke_width(style::SS))
        .axis_style(style::INK.stroke_width(style::SS))
        .set_all_tick_mark_size(px(5))
        .draw()
        .map_err(err)?;

    let mut legend = false;
    for (label, value) in &references {
        let stroke = ShapeStyle {
            color: style::REFERENCE.to_rgba(),
            filled: false,
            stroke_width: 2 * style::SS,
        };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x.min, *value), (x.max, *value)],
                px(8),
                px(6),
                stroke,
            ))
            .map_err(err)?;
        if !label.is_empty() {
            legend = true;
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(err)?
                .label(*label)
                .legend(move |c| legend_sample(c, stroke, Dash::Dashed));
        }
    }

    let mut any_point = false;
    for series in &panel.series {
        let stroke = style::stroke(series.style);
        for run in finite_runs(&series.points) {
            any_point = true;
            draw_run(&mut chart, run, series.style, stroke).map_err(err)?;
        }
        if !series.label.is_empty() {
            legend = true;
            let dash = series.style.dash;
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(err)?
                .label(series.label.as_str())
                .legend(move |c| legend_sample(c, stroke, dash));
        }
    }
    if !any_point {
        chart
            .draw_series(std::iter::once(Text::new(
                "no data",
                (x.centre(), y.centre()),
                style::text(24.0)
                    .color(&style::REFERENCE)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(err)?;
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
    Ok(())
}

/// The chart type of every figure: f64 × f64 on the SVG backend.
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws one run of finite points: a line (solid or dashed), or a dot for a lone point.
pub(crate) fn draw_run(
    chart: &mut Chart<'_, '_>,
    run: Vec<(f64, f64)>,
    line: LineStyle,
    stroke: ShapeStyle,
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    if run.len() == 1 {
        chart.draw_series(std::iter::once(Circle::new(run[0], px(4), stroke.filled())))?;
        return Ok(());
    }
    match style::dash_pattern(line.dash) {
        None => chart.draw_series(LineSeries::new(run, stroke))?,
        Some((on, off)) => chart.draw_series(DashedLineSeries::new(run, on, off, stroke))?,
    };
    Ok(())
}

/// A legend sample: three path segments composed on an empty anchor element.
pub(crate) type LegendSample<DB> = ComposedElement<
    (i32, i32),
    DB,
    PathElement<(i32, i32)>,
    ComposedElement<(i32, i32), DB, PathElement<(i32, i32)>, PathElement<(i32, i32)>>,
>;

/// A 36 px legend sample of a line with dash pattern `dash`, at backend position `c`.
pub(crate) fn legend_sample<DB: DrawingBackend>(
    c: (i32, i32),
    stroke: ShapeStyle,
    dash: Dash,
) -> LegendSample<DB> {
    let segments: [(i32, i32); 3] = match dash {
        Dash::Solid => [(0, 36), (0, 36), (0, 36)],
        Dash::Dashed => [(0, 10), (15, 25), (30, 36)],
        Dash::Dotted => [(0, 3), (16, 19), (33, 36)],
    };
    let seg = |(a, b): (i32, i32)| PathElement::new(vec![(px(a), 0), (px(b), 0)], stroke);
    EmptyElement::at(c) + seg(segments[0]) + seg(segments[1]) + seg(segments[2])
}
