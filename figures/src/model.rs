//! The plain-data description of a figure: series, panels, shapes and their line styles.

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    /// A continuous line.
    #[default]
    Solid,
    /// Dashes (about 12 px on, 7 px off).
    Dashed,
    /// Short dots (about 3 px on, 5 px off).
    Dotted,
}

/// The look of a line: colour (an index into [`PALETTE`](crate::PALETTE)) and dash pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LineStyle {
    /// Index into the colour-blind-friendly [`PALETTE`](crate::PALETTE); wraps around.
    pub colour: usize,
    /// Solid, dashed or dotted.
    pub dash: Dash,
}

impl LineStyle {
    /// A solid line in palette colour `colour`.
    pub const fn solid(colour: usize) -> Self {
        Self {
            colour,
            dash: Dash::Solid,
        }
    }

    /// A dashed line in palette colour `colour`.
    pub const fn dashed(colour: usize) -> Self {
        Self {
            colour,
            dash: Dash::Dashed,
        }
    }

    /// A dotted line in palette colour `colour`.
    pub const fn dotted(colour: usize) -> Self {
        Self {
            colour,
            dash: Dash::Dotted,
        }
    }
}

/// One curve of a panel: `(x, y)` points joined in order.
///
/// Non-finite points are skipped and break the line; an isolated finite point is drawn as a dot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend entry; an empty label keeps the series out of the legend.
    pub label: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Colour and dash pattern.
    pub style: LineStyle,
}

/// One plot of a [`TimeFigure`]: its own title, y axis, series and reference lines.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Caption above the plot (may be empty).
    pub title: String,
    /// Label of the x axis, with its unit, e.g. `t (s)`.
    pub x_label: String,
    /// Label of the y axis, with its unit, e.g. `f (N)`.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Horizontal reference lines `(label, y)`, e.g. `("f_d = 4 N", 4.0)`; drawn dashed grey,
    /// labelled at their right end. Non-finite values are skipped.
    pub reference_lines: Vec<(String, f64)>,
}

/// Panels stacked vertically over a shared x range, under one title.
///
/// The PNG is [`FIGURE_WIDTH`](crate::FIGURE_WIDTH) px wide and at least 800 px high, taller
/// when there are more than two panels.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimeFigure {
    /// Title above all panels (may be empty).
    pub title: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// A geometric primitive of a [`PoseFigure`], in data units (metres).
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeKind {
    /// Straight segments through `points`; `closed` joins the last point back to the first.
    Polyline {
        /// Vertices in order.
        points: Vec<(f64, f64)>,
        /// Whether to close the outline.
        closed: bool,
    },
    /// A circle outline.
    Circle {
        /// Centre.
        centre: (f64, f64),
        /// Radius (its absolute value is used).
        radius: f64,
    },
    /// A segment with an arrowhead at `to` (e.g. a contact force).
    Arrow {
        /// Tail.
        from: (f64, f64),
        /// Head.
        to: (f64, f64),
    },
    /// Filled dots (e.g. joints or contact points).
    Points {
        /// Dot centres.
        points: Vec<(f64, f64)>,
    },
}

/// One labelled, styled shape of a [`PoseFigure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Shape2d {
    /// Legend entry; `None` (or an empty string) keeps the shape out of the legend.
    pub label: Option<String>,
    /// The geometry.
    pub kind: ShapeKind,
    /// Colour and dash pattern.
    pub style: LineStyle,
}

/// Planar geometry drawn with equal scales on both axes; bounds fit the shapes with a margin.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseFigure {
    /// Title above the plot (may be empty).
    pub title: String,
    /// Label of the x axis, e.g. `x (m)`.
    pub x_label: String,
    /// Label of the y axis, e.g. `y (m)`.
    pub y_label: String,
    /// The shapes, drawn in order (later ones on top).
    pub shapes: Vec<Shape2d>,
}
