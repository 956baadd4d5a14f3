//! The fit of a contour as a report (the shape, the hull, the pockets) and as the shape JSON a scenario's `object.shape` takes.

use serde::Serialize;
use sim_core::geometry::{ConvexFit, ConvexShape, ShapeError, default_tolerance_m, fit_convex};
use sim_core::math::Vec2;
use sim_core::scenario::{FilletRadii, RoundedPolygonConfig, ShapeConfig};

use crate::ImportError;

/// A pocket of the contour (where it is not convex), with its deepest point's position.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pocket {
    /// The hull vertex where the pocket starts (an index into the contour).
    pub from_point: usize,
    /// The hull vertex where it ends.
    pub to_point: usize,
    /// The contour point deepest inside the hull.
    pub deepest_point: usize,
    /// That point `[x, y]` (m), in the contour's coordinates.
    pub deepest_m: [f64; 2],
    /// Its depth below the hull's edge (m).
    pub depth_m: f64,
}

/// A contour fitted by its smoothed convex hull: what the CLI writes (`shape`) and what the
/// playground shows (the hull, the pockets).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShapeReport {
    /// The scenario's `object.shape`: the smoothed hull, centred on its centroid.
    pub shape: ShapeConfig,
    /// Whether the contour is convex to within the tolerance (no pockets).
    pub convex: bool,
    /// The tolerance of the fit and of the pockets (m).
    pub tolerance_m: f64,
    /// The contour `[x, y]` (m) as read or drawn.
    pub contour_m: Vec<[f64; 2]>,
    /// The hull's vertices, indices into the contour, counter-clockwise.
    pub hull: Vec<usize>,
    /// The pockets deeper than the tolerance.
    pub pockets: Vec<Pocket>,
    /// The centroid of the smoothed hull in the contour's coordinates (m): the shape is the
    /// hull moved by minus this.
    pub centroid_m: [f64; 2],
    /// The smallest fillet radius (m): the shape's curvature is at most its inverse.
    pub min_fillet_radius_m: f64,
    /// The smooth shape's boundary at [`OUTLINE_POINTS`] points evenly spaced in arc length,
    /// `[x, y]` (m) in the contour's coordinates: what a page draws over the contour.
    pub outline_m: Vec<[f64; 2]>,
}

/// Points of [`ShapeReport::outline_m`].
pub const OUTLINE_POINTS: u32 = 192;

impl ShapeReport {
    /// Fits `contour` (m) within `tolerance_m` (default: 1 % of its extent).
    ///
    /// # Errors
    /// sim-core's [`fit_convex`] errors (too few points, on one line, a bad tolerance).
    pub fn fit(contour: &[Vec2], tolerance_m: Option<f64>) -> Result<Self, ShapeError> {
        let tolerance = tolerance_m.unwrap_or_else(|| default_tolerance_m(contour));
        let fit: ConvexFit = fit_convex(contour, tolerance)?;
        let centred = fit.centred_shape()?;
        let at = |i: usize| contour.get(i).copied().unwrap_or(Vec2::ZERO);
        let xy = |v: Vec2| [v.x, v.y];
        let centroid = at(fit.hull.first().copied().unwrap_or(0))
            - centred.vertices().first().copied().unwrap_or(Vec2::ZERO);
        let radii = centred.fillet_radii_m().to_vec();
        let outline_m = (0..OUTLINE_POINTS)
            .map(|k| {
                let u = centred.period() * f64::from(k) / f64::from(OUTLINE_POINTS);
                xy(centred.eval(u).point + centroid)
            })
            .collect();
        Ok(Self {
            outline_m,
            min_fillet_radius_m: radii.iter().copied().fold(f64::INFINITY, f64::min),
            shape: ShapeConfig::RoundedPolygon(RoundedPolygonConfig {
                vertices_m: centred.vertices().iter().map(|&v| xy(v)).collect(),
                fillet_radii_m: Some(FilletRadii::Each(radii)),
            }),
            convex: fit.is_convex(),
            tolerance_m: tolerance,
            contour_m: contour.iter().map(|&v| xy(v)).collect(),
            pockets: fit
                .concavities
                .iter()
                .map(|c| Pocket {
                    from_point: c.from_point,
                    to_point: c.to_point,
                    deepest_point: c.deepest_point,
                    deepest_m: xy(at(c.deepest_point)),
                    depth_m: c.depth_m,
                })
                .collect(),
            hull: fit.hull,
            centroid_m: xy(centroid),
        })
    }

    /// The shape as JSON text (pretty), the value of a scenario's `object.shape`.
    pub fn shape_json(&self) -> String {
        serde_json::to_string_pretty(&self.shape).unwrap_or_default()
    }

    /// The whole report as JSON text (one line), what the wasm bindings return.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// `Ok` when the contour is convex; else [`ImportError::NonConvex`] listing its pockets
    /// (for a caller that takes only convex contours unless the hull is asked for).
    ///
    /// # Errors
    /// [`ImportError::NonConvex`].
    pub fn require_convex(&self, file: &str) -> Result<(), ImportError> {
        if self.convex {
            return Ok(());
        }
        let pockets: Vec<String> = self
            .pockets
            .iter()
            .map(|p| {
                format!(
                    "points {} to {} dip {:.3} mm inside the hull (deepest: point {} at ({:.4}, {:.4}) m)",
                    p.from_point,
                    p.to_point,
                    p.depth_m * 1e3,
                    p.deepest_point,
                    p.deepest_m[0],
                    p.deepest_m[1]
                )
            })
            .collect();
        Err(ImportError::NonConvex {
            file: file.to_owned(),
            pockets: pockets.join("; "),
        })
    }
}
