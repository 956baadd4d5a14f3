//! grasplab-import: the one shape importer, for the `grasplab shape import` command and, through the wasm bindings, the playground, so both give the same shape for the same file.
//!
//! A file is an SVG (its first closed path, in the file's own units: `viewBox` and
//! `width`/`height` map user units to CSS pixels, 96 per inch, hence metres; y flipped so that
//! up is up) or a CSV of points (header `x_m,y_m`, one point a line). The contour is fitted by
//! sim-core's smoothed convex hull ([`fit_convex`](sim_core::geometry::fit_convex)) and
//! written as a scenario's `object.shape` (`rounded_polygon`, centred on its centroid). A
//! contour that is not convex (within the tolerance) is reported with its pockets; the caller
//! decides whether to take the hull ([`ShapeReport::require_convex`]).
//!
//! Pure like sim-core (no files, clock, threads or printing; `clippy.toml`): bytes in, text
//! out. Modules: `svg` (the SVG contour), `points_csv` (the CSV contour), `report` (the fit as
//! a report and as the shape JSON).

mod points_csv;
mod report;
mod svg;

pub use report::{OUTLINE_POINTS, Pocket, ShapeReport};

use sim_core::geometry::ShapeError;
use sim_core::math::Vec2;

/// The file formats the importer reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// An SVG document.
    Svg,
    /// A CSV of points with the header `x_m,y_m`.
    Csv,
}

impl Format {
    /// The format of `file_name` by its ending (`.svg`, `.csv`, any case), else by its first
    /// non-blank byte (`<` is SVG, anything else CSV).
    pub fn of(file_name: &str, bytes: &[u8]) -> Self {
        let ending = std::path::Path::new(file_name).extension();
        let is = |e: &str| ending.is_some_and(|x| x.eq_ignore_ascii_case(e));
        if is("svg") {
            Self::Svg
        } else if is("csv") {
            Self::Csv
        } else if bytes
            .iter()
            .find(|b| !b.is_ascii_whitespace())
            .is_some_and(|&b| b == b'<')
        {
            Self::Svg
        } else {
            Self::Csv
        }
    }
}

/// Why a file was not imported; every message starts with the file's name and the part of it
/// (line, path) at fault.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The SVG could not be parsed.
    #[error("{file}: not a valid SVG document: {reason}")]
    Svg {
        /// The file's name.
        file: String,
        /// usvg's reason.
        reason: String,
    },
    /// The SVG has no closed path.
    #[error(
        "{file}: no closed path (a <path> whose first contour ends with Z, or a <rect>, <circle>, <ellipse> or <polygon>)"
    )]
    NoClosedPath {
        /// The file's name.
        file: String,
    },
    /// The CSV is not UTF-8 text.
    #[error("{file}: not UTF-8 text (byte {byte})")]
    NotText {
        /// The file's name.
        file: String,
        /// Offset of the first invalid byte.
        byte: usize,
    },
    /// The CSV's first line is not the header.
    #[error("{file} line 1: the header must be `x_m,y_m`, got `{found}`")]
    CsvHeader {
        /// The file's name.
        file: String,
        /// The first line as found.
        found: String,
    },
    /// A CSV line does not have two cells.
    #[error("{file} line {line}: needs 2 values (x_m,y_m), got {got}")]
    CsvColumns {
        /// The file's name.
        file: String,
        /// The line (1-based).
        line: usize,
        /// The number of cells found.
        got: usize,
    },
    /// A CSV cell is not a finite number.
    #[error("{file} line {line}: {column} is not a finite number: `{text}`")]
    CsvNumber {
        /// The file's name.
        file: String,
        /// The line (1-based).
        line: usize,
        /// The column's name.
        column: &'static str,
        /// The cell as found.
        text: String,
    },
    /// The contour has more points than a scenario accepts.
    #[error("{file}: {got} points, at most {max} are accepted")]
    TooManyPoints {
        /// The file's name.
        file: String,
        /// The number of points read.
        got: usize,
        /// The most accepted.
        max: usize,
    },
    /// The contour cannot be fitted (too few points, on one line, a bad tolerance).
    #[error("{file}: {source}")]
    Shape {
        /// The file's name.
        file: String,
        /// sim-core's reason, naming the field.
        source: ShapeError,
    },
    /// The contour is not convex and its hull was not asked for.
    #[error("{file}: the contour is not convex: {pockets}; use its convex hull instead (--hull)")]
    NonConvex {
        /// The file's name.
        file: String,
        /// The pockets, as text.
        pockets: String,
    },
}

/// The most points a contour may have (a scenario's polygon limit).
pub const MAX_POINTS: usize = sim_core::scenario::MAX_POINTS;

/// The contour of `bytes` (a file called `file_name`, format by [`Format::of`]) in metres.
///
/// # Errors
/// The SVG or CSV errors of [`ImportError`], naming the file and its part.
pub fn read_contour(file_name: &str, bytes: &[u8]) -> Result<Vec<Vec2>, ImportError> {
    let points = match Format::of(file_name, bytes) {
        Format::Svg => svg::contour(file_name, bytes)?,
        Format::Csv => points_csv::contour(file_name, bytes)?,
    };
    if points.len() > MAX_POINTS {
        return Err(ImportError::TooManyPoints {
            file: file_name.to_owned(),
            got: points.len(),
            max: MAX_POINTS,
        });
    }
    Ok(points)
}

/// Imports a file: its contour ([`read_contour`]) fitted by the smoothed convex hull within
/// `tolerance_m` (default: 1 % of the contour's extent).
///
/// # Errors
/// [`read_contour`]'s, and [`ImportError::Shape`] when the contour cannot be fitted.
pub fn import(
    file_name: &str,
    bytes: &[u8],
    tolerance_m: Option<f64>,
) -> Result<ShapeReport, ImportError> {
    let contour = read_contour(file_name, bytes)?;
    ShapeReport::fit(&contour, tolerance_m).map_err(|source| ImportError::Shape {
        file: file_name.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests;
