//! Time-series figures: panels stacked vertically over a shared x range.

use crate::chart::{self, Area, Axes, TITLE_BAND, draw_run};
use crate::error::FigureError;
use crate::model::{Dash, Panel, TimeFigure};
use crate::raster::FIGURE_WIDTH;
use crate::scale::{Extent, finite_runs};
use crate::style::px;
use crate::{font, style};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
        let body = chart::title_band(&root, title).map_err(|e| FigureError::draw(title, e))?;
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

fn draw_panel(area: &Area<'_>, panel: &Panel, x: Extent, title: &str) -> Result<(), FigureError> {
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

    let mut builder = chart::builder(area, 6);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, style::bold_text(26.0));
    }
    let axes = Axes {
        x,
        y,
        ticks: (X_TICKS, Y_TICKS),
        labels: (&panel.x_label, &panel.y_label),
    };
    let mut chart = chart::build(builder, &axes, 4).map_err(err)?;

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
            chart::legend_entry(&mut chart, label, stroke, Dash::Dashed).map_err(err)?;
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
            chart::legend_entry(&mut chart, &series.label, stroke, series.style.dash)
                .map_err(err)?;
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
        chart::draw_legend(&mut chart).map_err(err)?;
    }
    Ok(())
}
