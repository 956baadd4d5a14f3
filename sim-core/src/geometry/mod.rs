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
//! - [`ConvexShape::area_moments`] gives the enclosed region's area, centroid and polar moment
//!   (what a uniform density makes of it); a shape whose centroid is not its frame origin (a
//!   half disk, a polygon or spline off centre) is moved onto it by the scenario when the
//!   object's mass comes from a density.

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

    /// [`closest_point`](Self::closest_point) and the angle of its inward normal from the
    /// object frame's x axis (rad, `(-π, π]` up to rounding). Shapes that already know the
    /// angle (lines, arcs) override this to spare the contact stage one `atan2` per contact.
    fn closest_point_and_normal_angle(
        &self,
        query: Vec2,
        hint: Option<f64>,
    ) -> (ClosestPoint, f64) {
        let closest = self.closest_point(query, hint);
        let angle = closest.boundary.inward_normal.angle();
        (closest, angle)
    }

    /// The largest distance from the object-frame origin to a boundary point (m).
    fn bounding_radius_m(&self) -> f64;

    /// Area, centroid and polar second moment about the centroid of the region the boundary
    /// encloses (Green's theorem over the boundary, see [`moments`]), accurate to about 1e-13
    /// relative: a uniform density's mass and moment of inertia.
    fn area_moments(&self) -> AreaMoments;
}

mod circle;
pub mod convex_fit;
mod ellipse;
mod error;
mod half_disk;
pub mod moments;
mod piecewise;
mod polygon;
mod random_convex;
mod spline;
mod superellipse;
mod support;
#[cfg(test)]
mod tests_common;

pub use circle::Circle;
pub use convex_fit::{Concavity, ConvexFit, convex_hull, default_tolerance_m, fit_convex};
pub use ellipse::Ellipse;
pub use error::ShapeError;
pub use half_disk::HalfDisk;
pub use moments::AreaMoments;
pub use polygon::RoundedPolygon;
pub use random_convex::{MAX_HARMONICS, RandomConvex};
pub use spline::SmoothCurve;
pub use superellipse::{MAX_EXPONENT, Superellipse};

/// Any of the shapes, dispatching [`ConvexShape`] by `match` (no allocation, no vtable).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A circle.
    Circle(Circle),
    /// An ellipse.
    Ellipse(Ellipse),
    /// A half disk with optional corner fillets.
    HalfDisk(HalfDisk),
    /// A convex polygon with optional fillets.
    RoundedPolygon(RoundedPolygon),
    /// A superellipse.
    Superellipse(Superellipse),
    /// A periodic cubic spline through points.
    SmoothCurve(SmoothCurve),
    /// A seeded random smooth convex shape.
    RandomConvex(RandomConvex),
}

/// Expands `$body` once per variant with `$s` bound to the inner shape.
macro_rules! dispatch {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            Shape::Circle($s) => $body,
            Shape::Ellipse($s) => $body,
            Shape::HalfDisk($s) => $body,
            Shape::RoundedPolygon($s) => $body,
            Shape::Superellipse($s) => $body,
            Shape::SmoothCurve($s) => $body,
            Shape::RandomConvex($s) => $body,
        }
    };
}

impl ConvexShape for Shape {
    fn period(&self) -> f64 {
        dispatch!(self, s => s.period())
    }

    fn eval(&self, param: f64) -> BoundaryPoint {
        dispatch!(self, s => s.eval(param))
    }

    fn arc_length(&self, param: f64) -> f64 {
        dispatch!(self, s => s.arc_length(param))
    }

    fn perimeter_m(&self) -> f64 {
        dispatch!(self, s => s.perimeter_m())
    }

    fn closest_point(&self, query: Vec2, hint: Option<f64>) -> ClosestPoint {
        dispatch!(self, s => s.closest_point(query, hint))
    }

    fn closest_point_and_normal_angle(
        &self,
        query: Vec2,
        hint: Option<f64>,
    ) -> (ClosestPoint, f64) {
        dispatch!(self, s => s.closest_point_and_normal_angle(query, hint))
    }

    fn bounding_radius_m(&self) -> f64 {
        dispatch!(self, s => s.bounding_radius_m())
    }

    fn area_moments(&self) -> AreaMoments {
        dispatch!(self, s => s.area_moments())
    }
}

macro_rules! impl_from {
    ($($t:ident),*) => {
        $(impl From<$t> for Shape {
            fn from(s: $t) -> Self {
                Shape::$t(s)
            }
        })*
    };
}

impl_from!(
    Circle,
    Ellipse,
    HalfDisk,
    RoundedPolygon,
    Superellipse,
    SmoothCurve,
    RandomConvex
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_dispatches_to_the_inner_shape() {
        let inner = HalfDisk::new(0.05, 0.004).unwrap();
        let shape = Shape::from(inner.clone());
        let q = Vec2::new(-0.03, 0.07);
        assert_eq!(shape.closest_point(q, None), inner.closest_point(q, None));
        assert_eq!(shape.eval(0.123), inner.eval(0.123));
        assert_eq!(shape.period(), inner.period());
        assert_eq!(shape.perimeter_m(), inner.perimeter_m());
        assert_eq!(shape.arc_length(0.1), inner.arc_length(0.1));
        assert_eq!(shape.bounding_radius_m(), inner.bounding_radius_m());
        let all: [Shape; 6] = [
            Circle::new(0.05).unwrap().into(),
            Ellipse::new(0.05, 0.03).unwrap().into(),
            inner.into(),
            RoundedPolygon::new(
                &[
                    Vec2::new(0.0, 0.0),
                    Vec2::new(0.1, 0.0),
                    Vec2::new(0.0, 0.1),
                ],
                &[0.0; 3],
            )
            .unwrap()
            .into(),
            Superellipse::new(0.05, 0.03, 4.0).unwrap().into(),
            SmoothCurve::new(&[
                Vec2::new(0.05, 0.0),
                Vec2::new(0.0, 0.05),
                Vec2::new(-0.05, 0.0),
                Vec2::new(-0.01, -0.04),
                Vec2::new(0.03, -0.03),
            ])
            .unwrap()
            .into(),
        ];
        for s in &all {
            assert!(s.perimeter_m() > 0.0);
            assert!((s.arc_length(s.period()) - s.perimeter_m()).abs() <= 1e-12 * s.perimeter_m());
        }
    }
}
