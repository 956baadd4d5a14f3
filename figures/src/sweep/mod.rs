//! Sweep figures: one final value of every run of a parameter study, over one swept parameter
//! (a line) or two (a heatmap), the runs that stopped early coloured by their stop reason.

mod heatmap;
mod line;
#[cfg(test)]
mod tests;

use crate::error::FigureError;
use crate::scale::{Extent, tick_formatter};
use crate::style::PALETTE;
use plotters::style::RGBColor;

/// How the values of a [`SweepAxis`] are placed.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum AxisScale {
    /// Numbers: a point's coordinate is its value.
    #[default]
    Numeric,
    /// Categories (e.g. a controller's name), shown in this order: a point's coordinate is its
    /// category's index.
    Categorical(Vec<String>),
}

/// One axis of a [`SweepFigure`]: a swept parameter.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SweepAxis {
    /// The label, with its unit, e.g. `controller.gamma_s_deg`.
    pub label: String,
    /// Numbers or categories.
    pub scale: AxisScale,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SweepPoint {
    /// The x parameter: its value, or its category's index.
    pub x: f64,
    /// The y parameter (heatmaps only; ignored by a line figure).
    pub y: f64,
    /// The final value plotted (NaN when the run has none, e.g. it could not start).
    pub value: f64,
    /// Why the run stopped early (`slipping`, `error`, …); `None` for a run that finished.
    pub stop: Option<String>,
}

/// A parameter study's final values: a line over `x` (`y` is `None`), or a heatmap over `x`
/// and `y`.
///
/// Line: every run is a marker (finished runs in blue, stopped ones as triangles in the colour
/// of their stop reason, with a legend); the line joins, at each x, the mean of the runs that
/// finished. When several runs share an x (other parameters varied), every one is drawn and
/// the caption says so. Heatmap: a cell per (x, y) pair, coloured by the mean of the values of
/// the runs that finished there (the caption gives the most runs a cell holds), with a colour
/// bar; a cell whose runs all stopped is filled with the colour of the most frequent stop
/// reason and hatched, and a cell where some stopped is outlined in it.
///
/// The PNG is [`FIGURE_WIDTH`](crate::FIGURE_WIDTH) × 800 px.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SweepFigure {
    /// Title above the plot (may be empty).
    pub title: String,
    /// The x parameter.
    pub x: SweepAxis,
    /// The y parameter of a heatmap; `None` for a line.
    pub y: Option<SweepAxis>,
    /// The value's label, with its unit, e.g. `φ0 (deg)`.
    pub value_label: String,
    /// The runs.
    pub points: Vec<SweepPoint>,
}

/// Height of a sweep figure, in pixels.
pub(crate) const HEIGHT: u32 = 800;

/// Renders the figure to an SVG document.
pub(crate) fn render_svg(fig: &SweepFigure) -> Result<String, FigureError> {
    crate::font::ensure_registered()?;
    match &fig.y {
        None => line::render_svg(fig),
        Some(y) => heatmap::render_svg(fig, y),
    }
}

/// The stop reasons of `points` in first-appearance order, each with its colour: the palette
/// without its blue (finished runs) and yellow (unreadable on white), in contrast order.
pub(crate) fn stop_reasons<'p>(
    points: impl IntoIterator<Item = &'p SweepPoint>,
) -> Vec<(&'p str, RGBColor)> {
    const ORDER: [usize; 6] = [1, 3, 4, 6, 5, 2];
    let mut reasons: Vec<&str> = Vec::new();
    for reason in points.into_iter().filter_map(|p| p.stop.as_deref()) {
        if !reasons.contains(&reason) {
            reasons.push(reason);
        }
    }
    reasons
        .into_iter()
        .enumerate()
        .map(|(k, r)| {
            let (red, green, blue) = PALETTE[ORDER[k % ORDER.len()]];
            (r, RGBColor(red, green, blue))
        })
        .collect()
}

/// The colour of stop reason `reason` in `reasons`.
pub(crate) fn reason_colour(reasons: &[(&str, RGBColor)], reason: &str) -> RGBColor {
    reasons
        .iter()
        .find(|(r, _)| *r == reason)
        .map_or(RGBColor(0, 0, 0), |(_, c)| *c)
}

/// The most labels a categorical axis gets (more categories are labelled every 2nd, 5th, …).
const MAX_CATEGORY_LABELS: usize = 12;
/// The longest category label shown, in characters (longer ones end in `…`).
const MAX_CATEGORY_CHARS: usize = 18;

/// Tick labels made at drawing time.
pub(crate) type TickLabels = Box<dyn Fn(&f64) -> String>;

/// The tick count and labels of an axis over `extent`: numbers, or the category names at their
/// indices (nothing between them).
pub(crate) fn axis_format(
    scale: &AxisScale,
    extent: Extent,
    numeric_ticks: usize,
) -> (usize, TickLabels) {
    match scale {
        AxisScale::Numeric => (
            numeric_ticks,
            Box::new(tick_formatter(extent, numeric_ticks)),
        ),
        AxisScale::Categorical(names) => {
            let names: Vec<String> = names.iter().map(|n| shortened(n)).collect();
            let ticks = names.len().clamp(1, MAX_CATEGORY_LABELS);
            let format = move |v: &f64| {
                let index = v.round();
                if (v - index).abs() > 1e-6 || index < 0.0 {
                    return String::new();
                }
                // A non-negative whole number below the category count (checked by `get`).
                #[expect(
                    clippy::cast_possible_truncation,
                    clippy::cast_sign_loss,
                    reason = "a non-negative whole f64; out-of-range indices are refused by get"
                )]
                let index = index as usize;
                names.get(index).cloned().unwrap_or_default()
            };
            (ticks, Box::new(format))
        }
    }
}

fn shortened(name: &str) -> String {
    if name.chars().count() <= MAX_CATEGORY_CHARS {
        return name.to_owned();
    }
    let mut short: String = name.chars().take(MAX_CATEGORY_CHARS - 1).collect();
    short.push('…');
    short
}

/// Whether `v` is a coordinate on an axis of `scale`: finite, and a category's index on a
/// categorical axis.
pub(crate) fn on_axis(scale: &AxisScale, v: f64) -> bool {
    match scale {
        AxisScale::Numeric => v.is_finite(),
        AxisScale::Categorical(names) => {
            v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < names.len() as f64
        }
    }
}

/// `n` with the noun `one`/`many`: `1 run`, `3 runs`.
pub(crate) fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}
