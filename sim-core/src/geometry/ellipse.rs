//! An axis-aligned ellipse centred at the origin, parameterised by the eccentric angle `t` (point `(a cos t, b sin t)`), with a Gauss–Legendre arc-length table built at construction.

use super::ShapeError;
use super::circle::positive;
use super::support::{ArcTable, Samples, SmoothParam, smooth_convex_shape, uniform_arc_table};
use crate::math::{PI, Vec2, sin_cos};

/// Number of coarse samples of the global closest-point search.
const SAMPLES: usize = 128;
/// Number of initial intervals of the arc-length table.
const ARC_INTERVALS: usize = 64;

/// The parametric curve of the ellipse (the part the numerics need).
#[derive(Clone, Copy, Debug, PartialEq)]
struct EllipseCurve {
    a: f64,
    b: f64,
}

impl SmoothParam for EllipseCurve {
    fn period(&self) -> f64 {
        2.0 * PI
    }

    fn derivs(&self, t: f64) -> (Vec2, Vec2, Vec2) {
        let (s, c) = sin_cos(t);
        let p = Vec2::new(self.a * c, self.b * s);
        (p, Vec2::new(-self.a * s, self.b * c), -p)
    }

    fn speed(&self, t: f64) -> f64 {
        let (s, c) = sin_cos(t);
        libm::sqrt(self.a * self.a * s * s + self.b * self.b * c * c)
    }
}

/// An ellipse `(x/a)² + (y/b)² = 1` centred at the object-frame origin. Parameter: the
/// eccentric angle `t` in `[0, 2π)` (point `(a cos t, b sin t)`), counter-clockwise from
/// `(a, 0)`. Invariant: both semi-axes finite and > 0; the arc table matches them.
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipse {
    curve: EllipseCurve,
    arc: ArcTable,
    samples: Samples,
}

impl Ellipse {
    /// An ellipse with semi-axis `semi_axis_x_m` along x and `semi_axis_y_m` along y (m,
    /// finite, > 0).
    ///
    /// # Errors
    /// [`ShapeError::NotFinite`] or [`ShapeError::NotPositive`] naming the semi-axis.
    pub fn new(semi_axis_x_m: f64, semi_axis_y_m: f64) -> Result<Self, ShapeError> {
        let curve = EllipseCurve {
            a: positive("semi_axis_x_m", semi_axis_x_m)?,
            b: positive("semi_axis_y_m", semi_axis_y_m)?,
        };
        let arc = uniform_arc_table(&curve, ARC_INTERVALS);
        let samples = Samples::uniform(&curve, SAMPLES);
        Ok(Self {
            curve,
            arc,
            samples,
        })
    }

    /// Semi-axis along x (m).
    pub fn semi_axis_x_m(&self) -> f64 {
        self.curve.a
    }

    /// Semi-axis along y (m).
    pub fn semi_axis_y_m(&self) -> f64 {
        self.curve.b
    }
}

smooth_convex_shape!(Ellipse, |s| s.curve.a.max(s.curve.b));

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ConvexShape;
    use crate::geometry::tests_common as common;

    /// Perimeter by the Gauss–Kummer series `π(a+b) Σ binom(1/2, n)² hⁿ`.
    fn gauss_kummer(a: f64, b: f64) -> f64 {
        let ratio = (a - b) / (a + b);
        let h = ratio * ratio;
        let mut coeff = 1.0_f64; // binom(1/2, n)
        let mut hn = 1.0;
        let mut sum = 1.0;
        for n in 1..200 {
            coeff *= (0.5 - f64::from(n - 1)) / f64::from(n);
            hn *= h;
            sum += coeff * coeff * hn;
        }
        PI * (a + b) * sum
    }

    #[test]
    fn generic_properties() {
        common::check_all(&Ellipse::new(0.06, 0.035).unwrap(), &[]);
        common::check_all(&Ellipse::new(0.02, 0.09).unwrap(), &[]);
    }

    #[test]
    fn perimeter_matches_series() {
        for (a, b) in [(0.06, 0.035), (1.0, 0.5), (0.02, 0.09), (1.0, 1.0)] {
            let e = Ellipse::new(a, b).unwrap();
            let exact = gauss_kummer(a, b);
            assert!(
                (e.perimeter_m() - exact).abs() <= 1e-13 * exact,
                "{a} {b}: {} vs {exact}",
                e.perimeter_m()
            );
        }
    }

    #[test]
    fn quarter_arc_length_is_a_quarter() {
        let e = Ellipse::new(0.06, 0.035).unwrap();
        let q = e.arc_length(PI / 2.0);
        assert!((4.0 * q - e.perimeter_m()).abs() <= 1e-13 * e.perimeter_m());
    }

    #[test]
    fn curvature_at_vertices() {
        let (a, b) = (0.06, 0.035);
        let e = Ellipse::new(a, b).unwrap();
        assert!((e.eval(0.0).curvature_per_m - a / (b * b)).abs() <= 1e-12 * a / (b * b));
        assert!((e.eval(PI / 2.0).curvature_per_m - b / (a * a)).abs() <= 1e-12 * b / (a * a));
    }

    #[test]
    fn multiple_local_minima_resolved_globally() {
        // A slender ellipse: from (0, 2b) the far vertex (0, -b) is also a local minimum of the
        // distance; a hint there must still give the top vertex.
        let e = Ellipse::new(3.0, 1.0).unwrap();
        let q = Vec2::new(0.0, 2.0);
        let cp = e.closest_point(q, Some(3.0 * PI / 2.0));
        assert!((cp.boundary.point - Vec2::new(0.0, 1.0)).norm() <= 1e-12);
        assert!((cp.signed_distance_m - 1.0).abs() <= 1e-12);
    }

    #[test]
    fn constructor_errors_name_the_field() {
        let e = Ellipse::new(-1.0, 1.0).unwrap_err();
        assert_eq!(
            e,
            ShapeError::NotPositive {
                field: "semi_axis_x_m",
                value: -1.0
            }
        );
        assert!(e.to_string().contains("semi_axis_x_m"));
        let e = Ellipse::new(1.0, f64::INFINITY).unwrap_err();
        assert!(matches!(
            e,
            ShapeError::NotFinite {
                field: "semi_axis_y_m",
                ..
            }
        ));
        assert!(e.to_string().contains("semi_axis_y_m"));
    }
}
