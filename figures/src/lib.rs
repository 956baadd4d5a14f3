//! Publication-quality SVG and PNG figures from plain data, with an embedded font.
//!
//! Two kinds of figure:
//!
//! - [`TimeFigure`]: panels stacked vertically over a shared x range (time series such as the
//!   contact forces or joint angles of a grasp), each with its own y axis, legend and optional
//!   horizontal reference lines (e.g. `f_d = 4 N`).
//! - [`PoseFigure`]: planar geometry (finger links, fingertips, the object, force arrows) drawn
//!   with an equal aspect ratio, so a circle stays a circle.
//! - [`SweepFigure`]: a parameter study's final values over one swept parameter (a line) or two
//!   (a heatmap), on numeric or categorical axes, the runs that stopped early coloured by their
//!   stop reason.
//!
//! The SVG is produced by `plotters`; the PNG is rasterised from that SVG by `resvg`, so the two
//! carry the same content. Text is laid out and rendered with `DejaVu Sans`, which is compiled
//! into the crate (see `assets/`): no system font is looked up, and the output is the same on a
//! machine without any font installed.
//!
//! Bad data never panics: non-finite points are skipped (a line breaks at them), degenerate
//! ranges (a single point, identical x values) are widened, and a figure with nothing to show
//! gives a [`FigureError`].
//!
//! ```no_run
//! use grasplab_figures::{LineStyle, Panel, Series, TimeFigure, write_time_figure};
//! use std::path::Path;
//!
//! let fig = TimeFigure {
//!     title: "Contact forces".into(),
//!     panels: vec![Panel {
//!         title: "Normal forces".into(),
//!         x_label: "t (s)".into(),
//!         y_label: "f (N)".into(),
//!         series: vec![Series {
//!             label: "f_1".into(),
//!             points: (0..100).map(|i| (f64::from(i) * 0.05, 4.0)).collect(),
//!             style: LineStyle::solid(0),
//!         }],
//!         reference_lines: vec![("f_d = 4 N".into(), 4.0)],
//!     }],
//! };
//! write_time_figure(&fig, Path::new("forces.svg"), Path::new("forces.png"))?;
//! # Ok::<(), grasplab_figures::FigureError>(())
//! ```

mod chart;
mod error;
mod font;
mod model;
mod pose;
mod raster;
mod scale;
mod style;
mod sweep;
mod time;

pub use error::FigureError;
pub use model::{Dash, LineStyle, Panel, PoseFigure, Series, Shape2d, ShapeKind, TimeFigure};
pub use raster::{FIGURE_WIDTH, RenderedFigure};
pub use style::{PALETTE, palette_colour};
pub use sweep::{AxisScale, SweepAxis, SweepFigure, SweepPoint};

use std::path::Path;

/// Renders a [`TimeFigure`] to an SVG document (UTF-8 text).
///
/// # Errors
/// [`FigureError::NoPanels`] or [`FigureError::NoData`] when there is nothing to draw,
/// [`FigureError::Draw`] if the plotting backend fails.
pub fn time_figure_svg(fig: &TimeFigure) -> Result<String, FigureError> {
    time::render_svg(fig)
}

/// Renders a [`TimeFigure`] to both SVG text and PNG bytes, in memory.
///
/// # Errors
/// As [`time_figure_svg`], plus [`FigureError::Raster`] or [`FigureError::PngEncode`].
pub fn render_time_figure(fig: &TimeFigure) -> Result<RenderedFigure, FigureError> {
    raster::rendered(time::render_svg(fig)?)
}

/// Renders a [`TimeFigure`] and writes it as SVG to `svg_path` and PNG to `png_path`.
///
/// Nothing is written unless both renderings succeed. Parent directories are not created.
///
/// # Errors
/// As [`render_time_figure`], plus [`FigureError::Write`] naming the path that could not be
/// written.
pub fn write_time_figure(
    fig: &TimeFigure,
    svg_path: &Path,
    png_path: &Path,
) -> Result<(), FigureError> {
    render_time_figure(fig)?.write(svg_path, png_path)
}

/// Renders a [`PoseFigure`] to an SVG document (UTF-8 text).
///
/// # Errors
/// [`FigureError::NoData`] when no shape has a finite coordinate, [`FigureError::Draw`] if the
/// plotting backend fails.
pub fn pose_figure_svg(fig: &PoseFigure) -> Result<String, FigureError> {
    pose::render_svg(fig)
}

/// Renders a [`PoseFigure`] to both SVG text and PNG bytes, in memory.
///
/// # Errors
/// As [`pose_figure_svg`], plus [`FigureError::Raster`] or [`FigureError::PngEncode`].
pub fn render_pose_figure(fig: &PoseFigure) -> Result<RenderedFigure, FigureError> {
    raster::rendered(pose::render_svg(fig)?)
}

/// Renders a [`PoseFigure`] and writes it as SVG to `svg_path` and PNG to `png_path`.
///
/// Nothing is written unless both renderings succeed. Parent directories are not created.
///
/// # Errors
/// As [`render_pose_figure`], plus [`FigureError::Write`] naming the path that could not be
/// written.
pub fn write_pose_figure(
    fig: &PoseFigure,
    svg_path: &Path,
    png_path: &Path,
) -> Result<(), FigureError> {
    render_pose_figure(fig)?.write(svg_path, png_path)
}

/// Renders a [`SweepFigure`] to an SVG document (UTF-8 text).
///
/// # Errors
/// [`FigureError::NoData`] when no run can be placed (a line also needs a finite value),
/// [`FigureError::RangeTooWide`] for values beyond `f64`'s arithmetic, [`FigureError::Draw`] if
/// the plotting backend fails.
pub fn sweep_figure_svg(fig: &SweepFigure) -> Result<String, FigureError> {
    sweep::render_svg(fig)
}

/// Renders a [`SweepFigure`] to both SVG text and PNG bytes, in memory.
///
/// # Errors
/// As [`sweep_figure_svg`], plus [`FigureError::Raster`] or [`FigureError::PngEncode`].
pub fn render_sweep_figure(fig: &SweepFigure) -> Result<RenderedFigure, FigureError> {
    raster::rendered(sweep::render_svg(fig)?)
}

/// Rasterises any SVG document to PNG bytes with the embedded font (no system fonts).
///
/// Useful for a server that caches SVG and converts on request. The PNG has the SVG's size in
/// pixels (one SVG user unit per pixel).
///
/// # Errors
/// [`FigureError::Raster`] if the SVG does not parse or has a zero size,
/// [`FigureError::PngEncode`] if encoding fails.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, FigureError> {
    raster::svg_to_png(svg)
}
