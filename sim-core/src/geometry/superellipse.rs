//! The superellipse `|x/a|ⁿ + |y/b|ⁿ = 1` (n ≥ 2) in the polar parameterisation `c(θ) = r(θ)(cos θ, sin θ)` with analytic `r'`, `r''`, evaluated with scaled powers so no term overflows.

use super::ShapeError;
use super::circle::positive;
use super::support::{
    ArcTable, Samples, SmoothParam, max_radius, smooth_convex_shape, uniform_arc_table,
};
use crate::math::{PI, Vec2, sin_cos};

/// Number of coarse samples of the global closest-point search.
const SAMPLES: usize = 256;
/// Number of initial intervals of the arc-length table (a multiple of 4, so the axes, where
/// `r` is least smooth for non-even `n`, are breaks).
const ARC_INTERVALS: usize = 64;
/// Exclusive upper bound of the exponent (the corners' radius of curvature shrinks like
/// `1/n`; beyond this the coarse search and the arc table would need more resolution).
pub const MAX_EXPONENT: f64 = 100.0;

#[derive(Clone, Copy, Debug, PartialEq)]
struct SuperCurve {
    a: f64,
    b: f64,
    n: f64,
}

impl SuperCurve {
    /// `(r, r', r'')` at polar angle `theta`.
    fn radius(&self, theta: f64) -> (f64, f64, f64) {
        let (s, c) = sin_cos(theta);
        let n = self.n;
        // X = |c|/a, Y = |s|/b, scaled by m = max(X, Y) > 0 so every power is ≤ 1.
        let x = c.abs() / self.a;
        let y = s.abs() / self.b;
        let m = x.max(y);
        let (xs, ys) = (x / m, y / m);
        let xn2 = libm::pow(xs, n - 2.0); // X̂^(n-2)
        let yn2 = libm::pow(ys, n - 2.0);
        let xn = xn2 * xs * xs;
        let yn = yn2 * ys * ys;
        let g = xn + yn; // ĝ = g / mⁿ, in [1, 2]
        // g'/g and g''/g (scale invariant).
        let sgn_c = if c < 0.0 { -1.0 } else { 1.0 };
        let sgn_s = if s < 0.0 { -1.0 } else { 1.0 };
        let g1 = n * (-(s * sgn_c / self.a) * xn2 * xs + (c * sgn_s / self.b) * yn2 * ys) / (m * g);
        let g2 = n
            * ((-xn + (n - 1.0) * (s / self.a) * (s / self.a) * xn2 / (m * m))
                + ((n - 1.0) * (c / self.b) * (c / self.b) * yn2 / (m * m) - yn))
            / g;
        let r = 1.0 / (m * libm::pow(g, 1.0 / n));
        let r1 = -r * g1 / n;
        let r2 = -(r / n) * ((-1.0 / n - 1.0) * g1 * g1 + g2);
        (r, r1, r2)
    }
}

impl SmoothParam for SuperCurve {
    fn period(&self) -> f64 {
        2.0 * PI
    }

    fn derivs(&self, theta: f64) -> (Vec2, Vec2, Vec2) {
        let (r, r1, r2) = self.radius(theta);
        let u = Vec2::from_angle(theta);
        let w = u.perp();
        (u * r, u * r1 + w * r, u * (r2 - r) + w * (2.0 * r1))
    }

    fn speed(&self, theta: f64) -> f64 {
        let (r, r1, _) = self.radius(theta);
        libm::sqrt(r * r + r1 * r1)
    }
}

/// A superellipse `|x/a|ⁿ + |y/b|ⁿ = 1` centred at the object-frame origin (`n = 2` is an
/// ellipse; larger `n` approaches a rectangle, with zero curvature at the four axis points).
/// Parameter: the polar angle θ in `[0, 2π)` of the point, counter-clockwise from `(a, 0)`.
/// Invariant: `a, b > 0`, `2 ≤ n <` [`MAX_EXPONENT`], all finite.
#[derive(Clone, Debug, PartialEq)]
pub struct Superellipse {
    curve: SuperCurve,
    arc: ArcTable,
    samples: Samples,
    bounding_radius_m: f64,
}

impl Superellipse {
    /// A superellipse with semi-axes `a_m` along x and `b_m` along y (m, finite, > 0) and
    /// exponent `exponent` (finite, `2 ≤ exponent <` [`MAX_EXPONENT`]).
    ///
    /// # Errors
    /// [`ShapeError::NotFinite`] / [`ShapeError::NotPositive`] for `a_m`, `b_m`;
    /// [`ShapeError::NotFinite`], [`ShapeError::ExponentTooSmall`] or [`ShapeError::TooLarge`]
    /// for `exponent`.
    pub fn new(a_m: f64, b_m: f64, exponent: f64) -> Result<Self, ShapeError> {
        let a = positive("a_m", a_m)?;
        let b = positive("b_m", b_m)?;
        if !exponent.is_finite() {
            return Err(ShapeError::NotFinite {
                field: "exponent",
                value: exponent,
            });
        }
        if exponent < 2.0 {
            return Err(ShapeError::ExponentTooSmall { got: exponent });
        }
        if exponent >= MAX_EXPONENT {
            return Err(ShapeError::TooLarge {
                field: "exponent",
                value: exponent,
                max: MAX_EXPONENT,
            });
        }
        let curve = SuperCurve { a, b, n: exponent };
        let arc = uniform_arc_table(&curve, ARC_INTERVALS);
        let samples = Samples::uniform(&curve, SAMPLES);
        let bounding_radius_m = max_radius(&curve, &samples);
        Ok(Self {
            curve,
            arc,
            samples,
            bounding_radius_m,
        })
    }

    /// Semi-axis along x (m).
    pub fn a_m(&self) -> f64 {
        self.curve.a
    }

    /// Semi-axis along y (m).
    pub fn b_m(&self) -> f64 {
        self.curve.b
    }

    /// The exponent `n`.
    pub fn exponent(&self) -> f64 {
        self.curve.n
    }
}

smooth_convex_shape!(Superellipse, |s| s.bounding_radius_m);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tests_common as common;
    use crate::geometry::{ConvexShape, Ellipse};

    #[test]
    fn generic_properties() {
        for n in [2.0, 2.5, 4.0, 7.3] {
            let s = Superellipse::new(0.05, 0.03, n).unwrap();
            common::check_all(&s, &[]);
        }
    }

    #[test]
    fn generic_properties_high_exponent() {
        common::check_all(&Superellipse::new(0.05, 0.03, 30.0).unwrap(), &[]);
    }

    #[test]
    fn points_satisfy_the_equation() {
        let (a, b) = (0.05, 0.03);
        for n in [2.0, 3.0, 4.5, 10.0, 50.0] {
            let s = Superellipse::new(a, b, n).unwrap();
            for i in 0..400 {
                let p = s.eval(f64::from(i) * 0.0157).point;
                let lhs = libm::pow((p.x / a).abs(), n) + libm::pow((p.y / b).abs(), n);
                assert!((lhs - 1.0).abs() <= 1e-13, "n={n} i={i} lhs={lhs}");
            }
        }
    }

    #[test]
    fn exponent_two_is_the_ellipse() {
        let s = Superellipse::new(0.05, 0.03, 2.0).unwrap();
        let e = Ellipse::new(0.05, 0.03).unwrap();
        assert!((s.perimeter_m() - e.perimeter_m()).abs() <= 1e-14 * e.perimeter_m());
        for i in 0..50 {
            let b = s.eval(f64::from(i) * 0.13);
            let t = libm::atan2(b.point.y / 0.03, b.point.x / 0.05);
            let eb = e.eval(t);
            assert!((b.curvature_per_m - eb.curvature_per_m).abs() <= 1e-10 * eb.curvature_per_m);
            assert!((b.tangent - eb.tangent).norm() <= 1e-12);
        }
    }

    #[test]
    fn curvature_vanishes_on_axes_for_n_above_two() {
        let s = Superellipse::new(0.05, 0.03, 4.0).unwrap();
        for k in 0..4 {
            let b = s.eval(f64::from(k) * PI / 2.0);
            assert!(
                b.curvature_per_m.abs() <= 1e-9,
                "{k}: {}",
                b.curvature_per_m
            );
        }
        assert!((s.bounding_radius_m() - 0.05_f64.max(0.03)).abs() > 0.0);
        // The farthest point satisfies the equation and beats every sample.
        for i in 0..1000 {
            assert!(s.eval(f64::from(i) * 0.00628).point.norm() <= s.bounding_radius_m() + 1e-15);
        }
    }

    #[test]
    fn constructor_errors_name_the_field() {
        let e = Superellipse::new(0.0, 1.0, 4.0).unwrap_err();
        assert_eq!(
            e,
            ShapeError::NotPositive {
                field: "a_m",
                value: 0.0
            }
        );
        assert!(e.to_string().starts_with("a_m:"));
        let e = Superellipse::new(1.0, f64::NAN, 4.0).unwrap_err();
        assert!(matches!(e, ShapeError::NotFinite { field: "b_m", .. }));
        let e = Superellipse::new(1.0, 1.0, 1.5).unwrap_err();
        assert_eq!(e, ShapeError::ExponentTooSmall { got: 1.5 });
        assert_eq!(e.to_string(), "exponent: must be >= 2, got 1.5");
        let e = Superellipse::new(1.0, 1.0, f64::INFINITY).unwrap_err();
        assert!(matches!(
            e,
            ShapeError::NotFinite {
                field: "exponent",
                ..
            }
        ));
        let e = Superellipse::new(1.0, 1.0, 100.0).unwrap_err();
        assert!(matches!(
            e,
            ShapeError::TooLarge {
                field: "exponent",
                ..
            }
        ));
        assert!(e.to_string().starts_with("exponent: must be < 100"));
    }
}
