//! What time and pose figures draw the same way: the title band, the chart margins, the mesh,
//! data runs, and the legend with its line samples.

use crate::model::{Dash, LineStyle};
use crate::raster::FIGURE_WIDTH;
use crate::scale::{Extent, tick_formatter};
use crate::style;
use crate::style::px;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Height of the figure title band, in output pixels.
pub(crate) const TITLE_BAND: u32 = 60;

/// The chart type of every figure: f64 × f64 on the SVG backend.
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A drawing area of the SVG backend.
pub(crate) type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;

/// What drawing on the SVG backend can fail with.
pub(crate) type DrawError = DrawingAreaErrorKind<std::io::Error>;

/// Fills the figure white and writes `title` (if any) centred in the band at its top; gives
/// the area below the band.
pub(crate) fn title_band<'b>(root: &Area<'b>, title: &str) -> Result<Area<'b>, DrawError> {
    root.fill(&WHITE)?;
    let (band, body) = root.split_vertically(TITLE_BAND * style::SS);
    if !title.is_empty() {
        // Long titles get a smaller font, so that they fit the width (a bold DejaVu Sans
        // character is about 0.65 em wide on average).
        let fit = f64::from(FIGURE_WIDTH - 40) / (0.65 * title.chars().count() as f64);
        band.draw_text(
            title,
            &style::bold_text(fit.min(36.0)).pos(Pos::new(HPos::Center, VPos::Center)),
            (px(i32::try_from(FIGURE_WIDTH / 2).unwrap_or(0)), px(32)),
        )?;
    }
    Ok(body)
}

/// A chart builder on `area` with the margins and label areas of every figure, the plot
/// starting `margin_top` output pixels below the area's top.
pub(crate) fn builder<'a, 'b>(
    area: &'a Area<'b>,
    margin_top: i32,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_left(px(12))
        .margin_right(px(32))
        .margin_top(px(margin_top))
        .margin_bottom(px(6))
        .x_label_area_size(px(64))
        .y_label_area_size(px(112));
    builder
}

/// The axes of a chart: the ranges, the number of ticks and the label of each.
pub(crate) struct Axes<'l> {
    pub(crate) x: Extent,
    pub(crate) y: Extent,
    pub(crate) ticks: (usize, usize),
    pub(crate) labels: (&'l str, &'l str),
}

/// The chart of `builder` over the ranges of `axes`, with its mesh drawn: the grid (with
/// `light_lines` minor lines between major ones), the ticks and their labels, and the axis
/// labels.
pub(crate) fn build<'a, 'b>(
    builder: ChartBuilder<'a, 'b, SVGBackend<'b>>,
    axes: &Axes<'_>,
    light_lines: usize,
) -> Result<Chart<'a, 'b>, DrawError> {
    let x_format = tick_formatter(axes.x, axes.ticks.0);
    let y_format = tick_formatter(axes.y, axes.ticks.1);
    build_with(builder, axes, light_lines, (&x_format, &y_format))
}

/// A tick-label formatter of [`build_with`].
pub(crate) type Formatter<'f> = &'f dyn Fn(&f64) -> String;

/// As [`build`], with the tick labels of `formats` (x, y): e.g. category names.
pub(crate) fn build_with<'a, 'b>(
    mut builder: ChartBuilder<'a, 'b, SVGBackend<'b>>,
    axes: &Axes<'_>,
    light_lines: usize,
    formats: (Formatter<'_>, Formatter<'_>),
) -> Result<Chart<'a, 'b>, DrawError> {
    let (x, y) = (axes.x, axes.y);
    let mut chart = builder.build_cartesian_2d(x.min..x.max, y.min..y.max)?;
    chart
        .configure_mesh()
        .x_labels(axes.ticks.0)
        .y_labels(axes.ticks.1)
        .x_label_formatter(formats.0)
        .y_label_formatter(formats.1)
        .x_desc(axes.labels.0)
        .y_desc(axes.labels.1)
        .label_style(style::text(20.0))
        .axis_desc_style(style::text(23.0))
        .max_light_lines(light_lines)
        .bold_line_style(style::GRID_BOLD.stroke_width(style::SS))
        .light_line_style(style::GRID_LIGHT.stroke_width(style::SS))
        .axis_style(style::INK.stroke_width(style::SS))
        .set_all_tick_mark_size(px(5))
        .draw()?;
    Ok(chart)
}

/// Draws one run of finite points: a line (solid or dashed), or a dot for a lone point.
pub(crate) fn draw_run(
    chart: &mut Chart<'_, '_>,
    run: Vec<(f64, f64)>,
    line: LineStyle,
    stroke: ShapeStyle,
) -> Result<(), DrawError> {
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

/// Adds `label` to the legend, with a sample of a line of `stroke` dashed as `dash` (an empty
/// series carries the entry).
pub(crate) fn legend_entry<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    label: &str,
    stroke: ShapeStyle,
    dash: Dash,
) -> Result<(), DrawError> {
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(label)
        .legend(move |c| legend_sample(c, stroke, dash));
    Ok(())
}

/// Draws the legend box of the entries added, in the upper right corner.
pub(crate) fn draw_legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), DrawError> {
    draw_legend_at(chart, SeriesLabelPosition::UpperRight)
}

/// Draws the legend box of the entries added, at `position`.
pub(crate) fn draw_legend_at<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
) -> Result<(), DrawError> {
    chart
        .configure_series_labels()
        .position(position)
        .margin(px(10))
        .legend_area_size(px(44))
        .label_font(style::text(19.0))
        .background_style(WHITE.mix(0.88))
        .border_style(style::GRID_BOLD.stroke_width(style::SS))
        .draw()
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
