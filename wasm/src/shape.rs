//! The shape importer and the convex fit for the page: grasplab-import's, the very code `grasplab shape import` runs, so a file gives the same shape in the page as on the command line.

use grasplab_import::ShapeReport;
use sim_core::math::Vec2;
use wasm_bindgen::prelude::*;

use crate::{Error, error};

/// Imports a dropped file (`fileName` decides SVG or CSV by its ending, else its first byte):
/// the report as JSON text, `{shape, convex, tolerance_m, contour_m, hull, pockets,
/// centroid_m, min_fillet_radius_m}` (`shape` is the scenario's `object.shape`, what
/// `grasplab shape import` writes). `toleranceM` defaults to 1 % of the contour's extent.
///
/// # Errors
/// The importer's message, naming the file and the part at fault (`e.csv line 3: y_m is not a
/// finite number: `abc``).
#[wasm_bindgen(js_name = importShape)]
pub fn import_shape(
    file_name: &str,
    bytes: &[u8],
    tolerance_m: Option<f64>,
) -> Result<String, Error> {
    grasplab_import::import(file_name, bytes, tolerance_m)
        .map(|r| r.to_json())
        .map_err(error)
}

/// Fits a drawn contour, `pointsM` flat as `[x0, y0, x1, y1, …]` (m), by its smoothed convex
/// hull: the report JSON of [`import_shape`], with the pockets where it is not convex.
///
/// # Errors
/// An odd number of coordinates, or sim-core's fit error naming `points` or `tolerance_m`.
#[wasm_bindgen(js_name = fitContour)]
pub fn fit_contour(points_m: &[f64], tolerance_m: Option<f64>) -> Result<String, Error> {
    if !points_m.len().is_multiple_of(2) {
        return Err(Error(format!(
            "points: needs x and y per point, got {} numbers",
            points_m.len()
        )));
    }
    let points: Vec<Vec2> = points_m
        .chunks_exact(2)
        .map(|c| match c {
            [x, y] => Vec2::new(*x, *y),
            _ => Vec2::ZERO,
        })
        .collect();
    ShapeReport::fit(&points, tolerance_m)
        .map(|r| r.to_json())
        .map_err(error)
}
