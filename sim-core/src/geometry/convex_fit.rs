//! Convexity-preserving smoothing of a closed contour (drawn, or imported from a file): its convex hull as a [`RoundedPolygon`] whose fillets stay within a tolerance of every hull vertex, and a report of where the contour is not convex (its pockets deeper than the tolerance).
//!
//! Why the hull and fillets: a rounded convex polygon is convex by construction (every fillet
//! turns left, every edge is straight), its curvature is bounded by the smallest fillet's
//! `1/r`, and its area moments are exact (lines and arcs). An interpolating spline through the
//! same points is not convex in general (`SmoothCurve`'s own test: a square's corners and
//! edge midpoints overshoot).
//!
//! The fillet at a hull vertex turning by `φ` is the largest radius `r` that
//! - keeps the boundary within `tolerance_m` of the vertex: the arc's nearest point is
//!   `r (1/cos(φ/2) − 1)` from it, so `r ≤ tol cos(φ/2) / (1 − cos(φ/2))`;
//! - leaves a straight part on both adjacent edges: `r tan(φ/2) ≤ 0.45 ·` the shorter edge
//!   (two fillets use at most 90 % of an edge);
//! - stays below `100 ×` the contour's extent (a vertex with almost no turn).
//!
//! So every hull vertex lies within `tolerance_m` of the smooth boundary, and every contour
//! point within its distance to the hull plus `tolerance_m`.

use super::ConvexShape;
use super::ShapeError;
use super::error::check_point_list;
use super::polygon::RoundedPolygon;
use crate::math::Vec2;

const FIELD: &str = "points";
/// The share of an edge one fillet may take (two fillets leave 10 % of it straight).
const ROOM: f64 = 0.45;
/// A hull turn whose cross product is at most this fraction of the extent² is collinear.
const COLLINEAR: f64 = 1e-12;
/// Largest fillet radius, as a multiple of the contour's extent.
const MAX_RADIUS_PER_EXTENT: f64 = 100.0;

/// A pocket of the contour: the contour points strictly between two consecutive hull
/// vertices (a "lid"), reported when the deepest of them lies more than the tolerance inside
/// the lid. Indices are the input's; a fit lists them by `from_point`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Concavity {
    /// The hull vertex where the pocket starts (counter-clockwise).
    pub from_point: usize,
    /// The hull vertex where it ends.
    pub to_point: usize,
    /// The contour point farthest inside the lid.
    pub deepest_point: usize,
    /// Its distance from the lid's line (m), > the tolerance.
    pub depth_m: f64,
}

/// A contour fitted by its smoothed convex hull.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexFit {
    /// The hull's vertices as indices into the input, counter-clockwise (collinear points
    /// dropped).
    pub hull: Vec<usize>,
    /// Where the contour leaves its hull by more than the tolerance; empty when it is convex
    /// to within the tolerance.
    pub concavities: Vec<Concavity>,
    /// The tolerance used (m).
    pub tolerance_m: f64,
    /// The smoothed hull, in the input's coordinates.
    pub shape: RoundedPolygon,
}

impl ConvexFit {
    /// Whether the contour is convex to within the tolerance (no concavity).
    pub fn is_convex(&self) -> bool {
        self.concavities.is_empty()
    }

    /// The smoothed hull moved so that its centroid (uniform density) is the origin, the
    /// object frame's convention.
    ///
    /// # Errors
    /// None in practice (a translation keeps the polygon valid); the constructor's errors.
    pub fn centred_shape(&self) -> Result<RoundedPolygon, ShapeError> {
        let c = self.shape.area_moments().centroid_m;
        let moved: Vec<Vec2> = self.shape.vertices().iter().map(|&v| v - c).collect();
        RoundedPolygon::new(&moved, self.shape.fillet_radii_m())
    }
}

/// The default tolerance for a contour: 1 % of its bounding box's diagonal (m).
pub fn default_tolerance_m(points: &[Vec2]) -> f64 {
    0.01 * extent(points)
}

/// The bounding box's diagonal of `points` (m; 0 for fewer than two points).
fn extent(points: &[Vec2]) -> f64 {
    let (mut lo, mut hi) = (
        Vec2::new(f64::INFINITY, f64::INFINITY),
        Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for p in points {
        lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    if points.len() < 2 {
        0.0
    } else {
        (hi - lo).norm()
    }
}

/// The convex hull of `points` (Andrew's monotone chain): indices, counter-clockwise from the
/// lowest-leftmost point, collinear and repeated points dropped.
///
/// # Errors
/// [`ShapeError::TooFewPoints`], [`ShapeError::NotFinitePoint`], [`ShapeError::Collinear`]
/// (fewer than three hull vertices: no area).
pub fn convex_hull(points: &[Vec2]) -> Result<Vec<usize>, ShapeError> {
    check_point_list(FIELD, points, 3)?;
    let at = |i: usize| points.get(i).copied().unwrap_or(Vec2::ZERO);
    let eps = COLLINEAR * extent(points) * extent(points);
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        at(a)
            .x
            .total_cmp(&at(b).x)
            .then(at(a).y.total_cmp(&at(b).y))
            .then(a.cmp(&b))
    });
    // Whether `p` turns strictly left after the chain's last two points.
    let turns_left = |chain: &[usize], p: usize| match chain {
        [.., a, b] => (at(*b) - at(*a)).cross(at(p) - at(*b)) > eps,
        _ => true,
    };
    let half = |pass: &mut dyn Iterator<Item = usize>| {
        let mut chain: Vec<usize> = Vec::new();
        for p in pass {
            while chain.len() >= 2 && !turns_left(&chain, p) {
                chain.pop();
            }
            chain.push(p);
        }
        chain.pop();
        chain
    };
    let mut hull = half(&mut order.iter().copied());
    hull.extend(half(&mut order.iter().rev().copied()));
    if hull.len() < 3 {
        return Err(ShapeError::Collinear { field: FIELD });
    }
    Ok(hull)
}

/// Fits the closed contour `points` (m, either orientation, at least 3, the last point not a
/// repeat of the first) by its smoothed convex hull, with the boundary within `tolerance_m`
/// of every hull vertex, and reports its pockets deeper than `tolerance_m`.
///
/// # Errors
/// [`ShapeError::NotPositive`] / [`ShapeError::NotFinite`] for `tolerance_m`, and
/// [`convex_hull`]'s errors.
pub fn fit_convex(points: &[Vec2], tolerance_m: f64) -> Result<ConvexFit, ShapeError> {
    const TOL: &str = "tolerance_m";
    if !tolerance_m.is_finite() {
        return Err(ShapeError::NotFinite {
            field: TOL,
            value: tolerance_m,
        });
    }
    if tolerance_m <= 0.0 {
        return Err(ShapeError::NotPositive {
            field: TOL,
            value: tolerance_m,
        });
    }
    let hull = convex_hull(points)?;
    let at = |i: usize| points.get(i).copied().unwrap_or(Vec2::ZERO);
    let concavities = pockets(points, &hull, tolerance_m);
    let vertices: Vec<Vec2> = hull.iter().map(|&i| at(i)).collect();
    let max_radius = MAX_RADIUS_PER_EXTENT * extent(points);
    let h = vertices.len();
    let vert = |i: usize| vertices.get(i % h).copied().unwrap_or(Vec2::ZERO);
    let radii: Vec<f64> = (0..h)
        .map(|i| {
            let (d_in, d_out) = (vert(i + h) - vert(i + h - 1), vert(i + 1) - vert(i));
            let (l_in, l_out) = (d_in.norm(), d_out.norm());
            let (e_in, e_out) = (d_in / l_in, d_out / l_out);
            let (sin, cos) = (e_in.cross(e_out), e_in.dot(e_out));
            let half_tan = sin / (1.0 + cos);
            // cos(φ/2), and 1 − cos(φ/2) without cancellation: (1 − cos φ) / 2 / (1 + cos(φ/2))
            // with 1 − cos φ = sin² φ / (1 + cos φ).
            let c = libm::sqrt(0.5 * (1.0 + cos));
            let one_minus_c = 0.5 * sin * sin / (1.0 + cos) / (1.0 + c);
            let r_tolerance = tolerance_m * c / one_minus_c;
            let r_room = ROOM * l_in.min(l_out) / half_tan;
            r_tolerance.min(r_room).min(max_radius)
        })
        .collect();
    let shape = RoundedPolygon::new(&vertices, &radii)?;
    Ok(ConvexFit {
        hull,
        concavities,
        tolerance_m,
        shape,
    })
}

/// The pockets between consecutive hull vertices deeper than `tolerance_m`, walking the
/// contour in its counter-clockwise direction (reversed when it is given clockwise).
fn pockets(points: &[Vec2], hull: &[usize], tolerance_m: f64) -> Vec<Concavity> {
    let n = points.len();
    let at = |i: usize| points.get(i % n).copied().unwrap_or(Vec2::ZERO);
    let twice_area: f64 = (0..n).map(|i| at(i).cross(at(i + 1))).sum();
    let step = |i: usize| {
        if twice_area >= 0.0 {
            (i + 1) % n
        } else {
            (i + n - 1) % n
        }
    };
    let h = hull.len();
    let mut out = Vec::new();
    for k in 0..h {
        let (a, b) = (
            hull.get(k).copied().unwrap_or(0),
            hull.get((k + 1) % h).copied().unwrap_or(0),
        );
        let (pa, pb) = (at(a), at(b));
        let lid = (pb - pa) / (pb - pa).norm();
        let mut deepest = (a, 0.0_f64);
        let mut i = step(a);
        let mut walked = 0;
        while i != b && walked < n {
            let depth = lid.cross(at(i) - pa);
            if depth > deepest.1 {
                deepest = (i, depth);
            }
            i = step(i);
            walked += 1;
        }
        if deepest.1 > tolerance_m {
            out.push(Concavity {
                from_point: a,
                to_point: b,
                deepest_point: deepest.0,
                depth_m: deepest.1,
            });
        }
    }
    out.sort_by_key(|c| c.from_point);
    out
}

#[cfg(test)]
#[path = "convex_fit_tests.rs"]
mod tests;
