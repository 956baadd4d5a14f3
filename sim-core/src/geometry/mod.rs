//! Smooth closed convex object boundaries in the object frame: points, unit tangents, inward normals, signed curvature, arc length and robust closest points.
//!
//! Conventions (every shape obeys them; the contact stage relies on them):
//! - The boundary is traversed counter-clockwise as the parameter grows; the parameter is
//!   periodic with period [`ConvexShape::period`].
//! - `tangent` is the unit tangent in the direction of growing parameter; `inward_normal` is
//!   `tangent.perp()` (the tangent rotated by +90°), pointing into the object.
//! - `curvature_per_m` is `dψ/ds`, the rate at which the tangent angle ψ turns per metre of
//!   arc length: `> 0` on curved convex parts, exactly `0` on flat faces.
//! - Points are in the object frame, whose origin is the object's centre of mass.

use crate::math::Vec2;

/// A boundary point with its first- and second-order geometry, in the object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryPoint {
    /// The point on the boundary (m).
    pub point: Vec2,
    /// Unit tangent, counter-clockwise.
    pub tangent: Vec2,
    /// Unit normal pointing into the object (`tangent.perp()`).
    pub inward_normal: Vec2,
    /// Signed curvature `dψ/ds` (1/m); `0` on flat faces.
    pub curvature_per_m: f64,
}

/// The boundary point closest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestPoint {
    /// The boundary parameter of the closest point, in `[0, period)`.
    pub param: f64,
    /// The geometry at `param`.
    pub boundary: BoundaryPoint,
    /// Distance from the query point to `boundary.point` (m), positive when the query point is
    /// outside the object, negative inside.
    pub signed_distance_m: f64,
    /// `Some(k)` when the closest point is the sharp corner `k` (tangent discontinuity) and the
    /// query point lies strictly inside the corner's normal cone, so that no smooth part of the
    /// boundary has the query point on its normal line. `None` on smooth parts (including
    /// the end points of flat faces approached along their normal).
    pub corner: Option<usize>,
}

/// A smooth (piecewise, with optional sharp corners) closed convex boundary.
pub trait ConvexShape: core::fmt::Debug + Send + Sync {
    /// Length of the parameter interval; parameters are taken modulo it.
    fn period(&self) -> f64;

    /// The geometry at boundary parameter `param` (any real; reduced modulo the period).
    fn eval(&self, param: f64) -> BoundaryPoint;

    /// Arc length (m) from parameter 0 to `param`, for `param` in `[0, period)`; strictly
    /// increasing; `arc_length(period) == perimeter_m()`.
    fn arc_length(&self, param: f64) -> f64;

    /// Total boundary length (m).
    fn perimeter_m(&self) -> f64;

    /// The closest boundary point to `query` (object frame). `hint` is a parameter near the
    /// answer (e.g. the previous contact), used to warm-start; without it the search is global.
    /// With or without a hint, the answer is the global closest point for query points outside
    /// the object (convexity makes it unique).
    fn closest_point(&self, query: Vec2, hint: Option<f64>) -> ClosestPoint;

    /// The largest distance from the object-frame origin to a boundary point (m).
    fn bounding_radius_m(&self) -> f64;
}

mod tmp_circle;
pub use tmp_circle::Shape;
