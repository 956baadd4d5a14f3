//! A circle of radius `radius_m` centred at the origin, parameterised by arc length counter-clockwise from the point `(radius_m, 0)`.

use super::support::{reduce, unwrap_arc_length};
use super::{AreaMoments, BoundaryPoint, ClosestPoint, ConvexShape, ShapeError};
use crate::math::{PI, Vec2};

/// A circle centred at the object-frame origin. Parameter: arc length `s` in `[0, 2πR)` from
/// `(R, 0)`, counter-clockwise. Invariant: `radius_m` finite and > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    radius_m: f64,
}

impl Circle {
    /// A circle of radius `radius_m` (m, finite, > 0).
    ///
    /// # Errors
    /// [`ShapeError::NotFinite`] or [`ShapeError::NotPositive`] naming `radius_m`.
    pub fn new(radius_m: f64) -> Result<Self, ShapeError> {
        Ok(Self {
            radius_m: positive("radius_m", radius_m)?,
        })
    }

    /// The radius (m).
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    fn at_radial(self, radial: Vec2) -> BoundaryPoint {
        BoundaryPoint {
            point: radial * self.radius_m,
            tangent: radial.perp(),
            inward_normal: -radial,
            curvature_per_m: 1.0 / self.radius_m,
        }
    }
}

/// Checks that `value` is finite and > 0.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ShapeError> {
    if !value.is_finite() {
        Err(ShapeError::NotFinite { field, value })
    } else if value <= 0.0 {
        Err(ShapeError::NotPositive { field, value })
    } else {
        Ok(value)
    }
}

impl ConvexShape for Circle {
    fn period(&self) -> f64 {
        2.0 * PI * self.radius_m
    }

    fn eval(&self, param: f64) -> BoundaryPoint {
        let s = reduce(param, self.period());
        self.at_radial(Vec2::from_angle(s / self.radius_m))
    }

    fn arc_length(&self, param: f64) -> f64 {
        unwrap_arc_length(param, self.period(), self.perimeter_m(), |s| s)
    }

    fn perimeter_m(&self) -> f64 {
        self.period()
    }

    fn closest_point(&self, query: Vec2, hint: Option<f64>) -> ClosestPoint {
        let dist = query.norm();
        let (param, boundary) = if dist > 0.0 {
            let mut angle = libm::atan2(query.y, query.x);
            if angle < 0.0 {
                angle += 2.0 * PI;
            }
            (
                reduce(angle * self.radius_m, self.period()),
                self.at_radial(query / dist),
            )
        } else {
            // The centre: every point is nearest; keep the hint (continuity) or parameter 0.
            let s = reduce(hint.filter(|h| h.is_finite()).unwrap_or(0.0), self.period());
            (s, self.eval(s))
        };
        ClosestPoint {
            param,
            boundary,
            signed_distance_m: dist - self.radius_m,
            corner: None,
        }
    }

    fn bounding_radius_m(&self) -> f64 {
        self.radius_m
    }

    fn area_moments(&self) -> AreaMoments {
        let r2 = self.radius_m * self.radius_m;
        AreaMoments {
            area_m2: PI * r2,
            centroid_m: Vec2::ZERO,
            polar_moment_m4: 0.5 * PI * r2 * r2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tests_common as common;

    #[test]
    fn generic_properties() {
        let c = Circle::new(0.05).unwrap();
        common::check_all(&c, &[]);
    }

    #[test]
    fn perimeter_is_two_pi_r() {
        let c = Circle::new(0.07).unwrap();
        assert!((c.perimeter_m() - 2.0 * PI * 0.07).abs() <= 1e-15);
        // Arc length is exact: half way round is πR.
        assert!((c.arc_length(PI * 0.07) - PI * 0.07).abs() <= 1e-16);
    }

    #[test]
    fn curvature_is_one_over_r() {
        let c = Circle::new(0.04).unwrap();
        for i in 0..50 {
            let b = c.eval(f64::from(i) * 0.01);
            assert!((b.curvature_per_m - 25.0).abs() <= 1e-12);
            assert!((b.point.norm() - 0.04).abs() <= 1e-16);
        }
    }

    #[test]
    fn centre_query_is_sensible() {
        let c = Circle::new(0.04).unwrap();
        let cp = c.closest_point(Vec2::ZERO, Some(0.01));
        assert!((cp.param - 0.01).abs() <= 1e-15);
        assert!((cp.signed_distance_m + 0.04).abs() <= 1e-15);
    }

    #[test]
    fn constructor_errors_name_the_field() {
        let e = Circle::new(-0.01).unwrap_err();
        assert_eq!(
            e,
            ShapeError::NotPositive {
                field: "radius_m",
                value: -0.01
            }
        );
        assert_eq!(e.to_string(), "radius_m: must be > 0, got -0.01");
        let e = Circle::new(0.0).unwrap_err();
        assert!(matches!(
            e,
            ShapeError::NotPositive {
                field: "radius_m",
                ..
            }
        ));
        let e = Circle::new(f64::NAN).unwrap_err();
        assert!(matches!(
            e,
            ShapeError::NotFinite {
                field: "radius_m",
                ..
            }
        ));
        assert!(e.to_string().starts_with("radius_m: must be finite"));
    }
}
