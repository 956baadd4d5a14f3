//! A sweep over two parameters: one cell per (x, y) pair coloured by the mean of the finished
//! runs' values, with a colour bar; cells of stopped runs coloured by their stop reason.

use super::{AxisScale, HEIGHT, SweepAxis, SweepFigure, SweepPoint, axis_format, count, on_axis};
use crate::chart::{self, Area, Axes, DrawError};
use crate::error::FigureError;
use crate::raster::FIGURE_WIDTH;
use crate::scale::Extent;
use crate::style::{self, px};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const TICKS: usize = 8;
/// Width of the colour bar and legend column, in output pixels.
const SIDE: u32 = 330;
/// Slices of the colour bar.
const SLICES: usize = 64;
/// A cell whose runs have no value (and did not stop).
const NO_VALUE: RGBColor = RGBColor(0xBB, 0xBB, 0xBB);

/// The runs at one (x, y).
struct Cell<'p> {
    x: f64,
    y: f64,
    /// Sum and count of the finite values of the finished runs.
    sum: f64,
    finished: usize,
    runs: usize,
    /// Runs per stop reason, in first-appearance order.
    stops: Vec<(&'p str, usize)>,
}

impl Cell<'_> {
    fn mean(&self) -> Option<f64> {
        (self.finished > 0).then(|| self.sum / self.finished as f64)
    }

    /// The most frequent stop reason (the first seen of equals).
    fn main_stop(&self) -> Option<&str> {
        let most = self.stops.iter().map(|s| s.1).max()?;
        self.stops.iter().find(|s| s.1 == most).map(|s| s.0)
    }
}

fn cells<'p>(points: &[&'p SweepPoint]) -> Vec<Cell<'p>> {
    let mut cells: Vec<Cell<'p>> = Vec::new();
    for p in points {
        let index = if let Some(i) = cells.iter().position(|c| c.x == p.x && c.y == p.y) {
            i
        } else {
            cells.push(Cell {
                x: p.x,
                y: p.y,
                sum: 0.0,
                finished: 0,
                runs: 0,
                stops: Vec::new(),
            });
            cells.len() - 1
        };
        let cell = &mut cells[index];
        cell.runs += 1;
        match p.stop.as_deref() {
            None if p.value.is_finite() => {
                cell.sum += p.value;
                cell.finished += 1;
            }
            None => {}
            Some(reason) => match cell.stops.iter_mut().find(|s| s.0 == reason) {
                Some(s) => s.1 += 1,
                None => cell.stops.push((reason, 1)),
            },
        }
    }
    cells
}

/// Where the cells of one axis lie: numbers span the midpoints to their neighbours, categories
/// their index ± ½.
struct Bins {
    centres: Vec<f64>,
    bounds: Vec<f64>,
}

impl Bins {
    fn of(scale: &AxisScale, coordinates: impl Iterator<Item = f64>) -> Self {
        if let AxisScale::Categorical(names) = scale {
            let n = names.len().max(1);
            return Self {
                centres: (0..n).map(|i| i as f64).collect(),
                bounds: (0..=n).map(|i| i as f64 - 0.5).collect(),
            };
        }
        let mut centres: Vec<f64> = coordinates.collect();
        centres.sort_by(f64::total_cmp);
        centres.dedup();
        let n = centres.len();
        let bounds = if n < 2 {
            let c = centres.first().copied().unwrap_or(0.0);
            let e = Extent { min: c, max: c }.widened();
            vec![e.min, e.max]
        } else {
            let mut b = vec![centres[0] - (centres[1] - centres[0]) / 2.0];
            b.extend(centres.windows(2).map(|w| w[0] / 2.0 + w[1] / 2.0));
            b.push(centres[n - 1] + (centres[n - 1] - centres[n - 2]) / 2.0);
            b
        };
        Self { centres, bounds }
    }

    fn extent(&self) -> Extent {
        Extent {
            min: self.bounds[0],
            max: self.bounds[self.bounds.len() - 1],
        }
    }

    /// The cell's edges around centre `c`.
    fn around(&self, c: f64) -> (f64, f64) {
        let i = self.centres.partition_point(|v| *v < c);
        let i = i.min(self.bounds.len() - 2);
        (self.bounds[i], self.bounds[i + 1])
    }
}

/// The viridis colour map at `t` in `[0, 1]` (perceptually uniform, colour-blind safe).
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let scaled = t * (STOPS.len() - 1) as f64;
    let k = (0..STOPS.len() - 1)
        .find(|&k| scaled <= (k + 1) as f64)
        .unwrap_or(STOPS.len() - 2);
    let f = scaled - k as f64;
    let mix = |a: u8, b: u8| {
        let v = f64::from(a) + (f64::from(b) - f64::from(a)) * f;
        #[expect(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            reason = "between two u8 values, rounded"
        )]
        let v = v.round().clamp(0.0, 255.0) as u8;
        v
    };
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Three diagonal hatch lines across the rectangle `(x0, y0)`–`(x1, y1)`.
fn hatch(x0: f64, y0: f64, x1: f64, y1: f64) -> [[(f64, f64); 2]; 3] {
    let at = |u: f64, v: f64| (x0 + (x1 - x0) * u, y0 + (y1 - y0) * v);
    [
        [at(0.0, 0.5), at(0.5, 1.0)],
        [at(0.0, 0.0), at(1.0, 1.0)],
        [at(0.5, 0.0), at(1.0, 0.5)],
    ]
}

/// Renders a heatmap to SVG.
pub(super) fn render_svg(fig: &SweepFigure, y_axis: &SweepAxis) -> Result<String, FigureError> {
    let title = fig.title.as_str();
    let err = |e: DrawError| FigureError::draw(title, e);
    let placed: Vec<&SweepPoint> = fig
        .points
        .iter()
        .filter(|p| on_axis(&fig.x.scale, p.x) && on_axis(&y_axis.scale, p.y))
        .collect();
    if placed.is_empty() {
        return Err(FigureError::NoData {
            title: title.to_owned(),
        });
    }
    let cells = cells(&placed);
    let xs = Bins::of(&fig.x.scale, cells.iter().map(|c| c.x));
    let ys = Bins::of(&y_axis.scale, cells.iter().map(|c| c.y));
    let (x, y) = (
        xs.extent().checked(title, "x")?,
        ys.extent().checked(title, "y")?,
    );
    let values = Extent::of(cells.iter().filter_map(Cell::mean))
        .map(|e| e.checked(title, "value").map(Extent::widened))
        .transpose()?;
    let reasons = super::stop_reasons(placed.iter().copied());
    let most = cells.iter().map(|c| c.runs).max().unwrap_or(0);
    let mut caption = if most > 1 {
        format!(
            "cell: mean of its finished runs (up to {most} runs a cell: other parameters varied)"
        )
    } else {
        String::new()
    };
    let unplaced = fig.points.len() - placed.len();
    if unplaced > 0 {
        let note = format!("{} off the axes not drawn", count(unplaced, "run", "runs"));
        caption = if caption.is_empty() {
            note
        } else {
            format!("{caption}; {note}")
        };
    }

    let mut svg = String::new();
    {
        let size = (FIGURE_WIDTH * style::SS, HEIGHT * style::SS);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let body = chart::title_band(&root, title).map_err(err)?;
        let (main, side) = body.split_horizontally((FIGURE_WIDTH - SIDE) * style::SS);
        let mut builder = chart::builder(&main, 6);
        if !caption.is_empty() {
            builder.caption(&caption, style::text(19.0));
        }
        let (x_ticks, x_format) = axis_format(&fig.x.scale, x, TICKS);
        let (y_ticks, y_format) = axis_format(&y_axis.scale, y, TICKS);
        let axes = Axes {
            x,
            y,
            ticks: (x_ticks, y_ticks),
            labels: (&fig.x.label, &y_axis.label),
        };
        let mut chart =
            chart::build_with(builder, &axes, 0, (&*x_format, &*y_format)).map_err(err)?;
        let white = WHITE.stroke_width(style::SS);
        for cell in &cells {
            let (x0, x1) = xs.around(cell.x);
            let (y0, y1) = ys.around(cell.y);
            // A fill reaching a hair into its neighbours, so that no seam shows between cells.
            let (ex, ey) = (x.span() * 8e-4, y.span() * 8e-4);
            let corners = [
                ((x0 - ex).max(x.min), (y0 - ey).max(y.min)),
                ((x1 + ex).min(x.max), (y1 + ey).min(y.max)),
            ];
            let stop_colour = cell.main_stop().map(|r| super::reason_colour(&reasons, r));
            let fill = match (cell.mean(), values, stop_colour) {
                (Some(v), Some(e), _) => viridis((v - e.min) / e.span()),
                (_, _, Some(c)) => c,
                _ => NO_VALUE,
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(corners, fill.filled())))
                .map_err(err)?;
            if cell.mean().is_none() && stop_colour.is_some() {
                chart
                    .draw_series(
                        hatch(x0, y0, x1, y1)
                            .into_iter()
                            .map(|s| PathElement::new(s.to_vec(), white)),
                    )
                    .map_err(err)?;
            }
        }
        // Outlines last, inside their cells, so that no neighbour covers them.
        for cell in cells.iter().filter(|c| c.mean().is_some()) {
            let Some(colour) = cell.main_stop().map(|r| super::reason_colour(&reasons, r)) else {
                continue;
            };
            let (x0, x1) = xs.around(cell.x);
            let (y0, y1) = ys.around(cell.y);
            let (dx, dy) = ((x1 - x0) * 0.03, (y1 - y0) * 0.03);
            let (x0, x1, y0, y1) = (x0 + dx, x1 - dx, y0 + dy, y1 - dy);
            let frame = vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    frame,
                    colour.stroke_width(4 * style::SS),
                )))
                .map_err(err)?;
        }
        let (bar, legend) = side.split_vertically(px(420));
        colour_bar(&bar, values, &fig.value_label).map_err(err)?;
        let counts = reasons
            .iter()
            .map(|&(r, c)| {
                let n = placed
                    .iter()
                    .filter(|p| p.stop.as_deref() == Some(r))
                    .count();
                (format!("{r} ({})", count(n, "run", "runs")), c)
            })
            .collect::<Vec<_>>();
        let mixed = cells
            .iter()
            .any(|c| c.mean().is_some() && !c.stops.is_empty());
        let empty = cells
            .iter()
            .any(|c| c.mean().is_none() && c.stops.is_empty());
        stop_legend(&legend, &counts, mixed, empty).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(crate::raster::downscale_header(svg))
}

/// The colour bar of the cells' values, or a note when no run finished.
fn colour_bar(area: &Area<'_>, values: Option<Extent>, label: &str) -> Result<(), DrawError> {
    let Some(e) = values else {
        area.draw(&Text::new(
            "no run finished",
            (px(20), px(60)),
            style::text(19.0).color(&style::REFERENCE),
        ))?;
        return Ok(());
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(px(48))
        .margin_bottom(px(10))
        .margin_left(px(20))
        .margin_right(px(170))
        .y_label_area_size(px(96))
        .build_cartesian_2d(0.0..1.0, e.min..e.max)?;
    let format = crate::scale::tick_formatter(e, 6);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(6)
        .y_label_formatter(&format)
        .y_desc(label)
        .label_style(style::text(18.0))
        .axis_desc_style(style::text(21.0))
        .axis_style(style::INK.stroke_width(style::SS))
        .set_all_tick_mark_size(px(5))
        .draw()?;
    let step = e.span() / SLICES as f64;
    // Each slice reaches into the next (drawn over it), so no seam shows between them.
    chart.draw_series((0..SLICES).map(|k| {
        let lo = e.min + step * k as f64;
        let t = (k as f64 + 0.5) / SLICES as f64;
        let hi = (lo + step * 1.8).min(e.max);
        Rectangle::new([(0.0, lo), (1.0, hi)], viridis(t).filled())
    }))?;
    Ok(())
}

/// The legend of the cells that are not coloured by value: a hatched swatch per stop reason
/// (`labels`), and notes for outlined and grey cells.
fn stop_legend(
    area: &Area<'_>,
    labels: &[(String, RGBColor)],
    mixed: bool,
    empty: bool,
) -> Result<(), DrawError> {
    let text = style::text(18.0).pos(Pos::new(HPos::Left, VPos::Center));
    let (left, swatch) = (px(20), px(30));
    let mut row = px(16);
    let mut entry = |area: &Area<'_>, label: &str, fill: Option<RGBColor>, hatched: bool| {
        if let Some(fill) = fill {
            let (x0, y0, x1, y1) = (left, row - px(11), left + swatch, row + px(11));
            area.draw(&Rectangle::new([(x0, y0), (x1, y1)], fill.filled()))?;
            if hatched {
                for s in hatch(f64::from(x0), f64::from(y0), f64::from(x1), f64::from(y1)) {
                    #[expect(
                        clippy::cast_possible_truncation,
                        reason = "pixel coordinates of a small swatch"
                    )]
                    let s = s.map(|(a, b)| (a.round() as i32, b.round() as i32));
                    area.draw(&PathElement::new(s.to_vec(), WHITE.stroke_width(style::SS)))?;
                }
            }
        }
        let x = if fill.is_some() {
            left + swatch + px(10)
        } else {
            left
        };
        area.draw(&Text::new(label.to_owned(), (x, row), text.clone()))?;
        row += px(34);
        Ok::<(), DrawError>(())
    };
    if !labels.is_empty() {
        entry(area, "stopped runs:", None, false)?;
        for (label, colour) in labels {
            entry(area, label, Some(*colour), true)?;
        }
    }
    if mixed {
        entry(area, "outlined: some runs stopped", None, false)?;
    }
    if empty {
        entry(area, "no value", Some(NO_VALUE), false)?;
    }
    Ok(())
}
