//! The half disk of the paper's simulations: flat face on the y axis, semicircular arc of radius `radius_m` centred at the origin bulging toward −x, optional tangent fillets at both corners; arc-length parameter from the start of the flat face.

use super::ShapeError;
use super::circle::positive;
use super::piecewise::{Piece, Piecewise, piecewise_convex_shape};
use crate::math::{PI, Vec2};

/// A half disk: the flat face lies on the object frame's y axis (`x = 0`, from `(0, −R)` to
/// `(0, R)` when the corners are sharp), the arc of radius `R` is centred at the origin and
/// bulges toward −x. With `fillet_radius_m = f > 0` both corners are rounded by circular fillets
/// of radius `f` tangent to the face and to the arc.
///
/// Parameter: arc length from the start (lower end) of the flat face, counter-clockwise:
/// flat face upward, upper fillet, big arc through `(−R, 0)`, lower fillet. With sharp corners,
/// corner 0 is `(0, −R)` at parameter 0 and corner 1 is `(0, R)` at parameter `2R`.
///
/// Note: the origin is the arc's centre (on the flat face), not the centre of mass, unless the
/// half disk is [`translated`](Self::translated).
/// Invariant: `R > 0`, `0 ≤ f < R/2`, finite.
#[derive(Clone, Debug, PartialEq)]
pub struct HalfDisk {
    radius_m: f64,
    fillet_radius_m: f64,
    arc_centre_m: Vec2,
    boundary: Piecewise,
}

impl HalfDisk {
    /// A half disk of radius `radius_m` (m, finite, > 0) whose two corners are rounded with
    /// fillets of radius `fillet_radius_m` (m, finite, `0 ≤ f < radius_m / 2`; 0 keeps them
    /// sharp).
    ///
    /// # Errors
    /// [`ShapeError::NotFinite`], [`ShapeError::NotPositive`] for `radius_m`;
    /// [`ShapeError::NotFinite`], [`ShapeError::Negative`] or [`ShapeError::TooLarge`] (the two
    /// fillets would meet and leave no flat face) for `fillet_radius_m`.
    pub fn new(radius_m: f64, fillet_radius_m: f64) -> Result<Self, ShapeError> {
        let r = positive("radius_m", radius_m)?;
        let f = fillet_radius_m;
        if !f.is_finite() {
            return Err(ShapeError::NotFinite {
                field: "fillet_radius_m",
                value: f,
            });
        }
        if f < 0.0 {
            return Err(ShapeError::Negative {
                field: "fillet_radius_m",
                value: f,
            });
        }
        if f >= 0.5 * r {
            return Err(ShapeError::TooLarge {
                field: "fillet_radius_m",
                value: f,
                max: 0.5 * r,
            });
        }
        let pieces = if f == 0.0 {
            vec![
                (
                    Piece::Line {
                        start: Vec2::new(0.0, -r),
                        dir: Vec2::new(0.0, 1.0),
                        len_m: 2.0 * r,
                    },
                    true,
                ),
                (
                    Piece::Arc {
                        centre: Vec2::ZERO,
                        radius_m: r,
                        start_rad: 0.5 * PI,
                        sweep_rad: PI,
                    },
                    true,
                ),
            ]
        } else {
            // Fillet centres (−f, ±h), internally tangent to the big circle: |c| = R − f.
            let h = libm::sqrt((r - f) * (r - f) - f * f);
            let top = libm::atan2(h, -f); // direction of the upper fillet centre, in (π/2, π)
            vec![
                (
                    Piece::Line {
                        start: Vec2::new(0.0, -h),
                        dir: Vec2::new(0.0, 1.0),
                        len_m: 2.0 * h,
                    },
                    false,
                ),
                (
                    Piece::Arc {
                        centre: Vec2::new(-f, h),
                        radius_m: f,
                        start_rad: 0.0,
                        sweep_rad: top,
                    },
                    false,
                ),
                (
                    Piece::Arc {
                        centre: Vec2::ZERO,
                        radius_m: r,
                        start_rad: top,
                        sweep_rad: 2.0 * (PI - top),
                    },
                    false,
                ),
                (
                    Piece::Arc {
                        centre: Vec2::new(-f, -h),
                        radius_m: f,
                        start_rad: 2.0 * PI - top,
                        sweep_rad: top,
                    },
                    false,
                ),
            ]
        };
        Ok(Self {
            radius_m: r,
            fillet_radius_m: f,
            arc_centre_m: Vec2::ZERO,
            boundary: Piecewise::new(&pieces),
        })
    }

    /// The same half disk moved by `offset_m` in the object frame (m), e.g. onto its centroid
    /// when the object's mass comes from a density.
    pub fn translated(&self, offset_m: Vec2) -> Self {
        Self {
            radius_m: self.radius_m,
            fillet_radius_m: self.fillet_radius_m,
            arc_centre_m: self.arc_centre_m + offset_m,
            boundary: self.boundary.translated(offset_m),
        }
    }

    /// The centre of the arc in the object frame (m): the origin unless
    /// [`translated`](Self::translated).
    pub fn arc_centre_m(&self) -> Vec2 {
        self.arc_centre_m
    }

    /// Radius of the arc (m).
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Radius of the corner fillets (m); 0 for sharp corners.
    pub fn fillet_radius_m(&self) -> f64 {
        self.fillet_radius_m
    }
}

piecewise_convex_shape!(HalfDisk);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ConvexShape;
    use crate::geometry::tests_common as common;

    #[test]
    fn translated_is_the_same_boundary_moved() {
        let h = HalfDisk::new(0.02, 0.003).unwrap();
        let offset = Vec2::new(0.0085, -0.001);
        let t = h.translated(offset);
        assert_eq!(t.arc_centre_m(), offset);
        assert!((t.perimeter_m() - h.perimeter_m()).abs() <= 1e-17);
        for i in 0..100 {
            let u = f64::from(i) * 0.0011;
            let (a, b) = (h.eval(u), t.eval(u));
            assert!((b.point - a.point - offset).norm() <= 1e-17);
            assert_eq!(b.tangent, a.tangent);
            let q = Vec2::from_angle(f64::from(i)) * 0.05;
            let (ca, cb) = (h.closest_point(q, None), t.closest_point(q + offset, None));
            assert!((ca.signed_distance_m - cb.signed_distance_m).abs() <= 1e-16);
            assert_eq!(ca.corner, cb.corner);
        }
        common::check_all(&t, &t.piecewise().joints());
    }

    #[test]
    fn generic_properties_sharp() {
        let h = HalfDisk::new(0.05, 0.0).unwrap();
        common::check_all(&h, &h.piecewise().joints());
    }

    #[test]
    fn generic_properties_filleted() {
        for f in [0.002, 0.01, 0.024] {
            let h = HalfDisk::new(0.05, f).unwrap();
            common::check_all(&h, &h.piecewise().joints());
        }
    }

    #[test]
    fn perimeter_closed_form() {
        let r = 0.05;
        let h = HalfDisk::new(r, 0.0).unwrap();
        assert!((h.perimeter_m() - (PI * r + 2.0 * r)).abs() <= 1e-15);
        let f = 0.01;
        let hd = HalfDisk::new(r, f).unwrap();
        let half_face = libm::sqrt((r - f) * (r - f) - f * f);
        let top = libm::atan2(half_face, -f);
        let expected = 2.0 * half_face + 2.0 * f * top + r * (2.0 * PI - 2.0 * top);
        assert!((hd.perimeter_m() - expected).abs() <= 1e-15);
    }

    #[test]
    fn sharp_corners_are_numbered_from_parameter_zero() {
        let r = 0.05;
        let h = HalfDisk::new(r, 0.0).unwrap();
        let c = h.piecewise().corners();
        assert_eq!(c.len(), 2);
        assert!((c[0].point - Vec2::new(0.0, -r)).norm() <= 1e-16 && c[0].param == 0.0);
        assert!((c[1].point - Vec2::new(0.0, r)).norm() <= 1e-16 && c[1].param == 2.0 * r);
        // Right-continuity: the corner parameter belongs to the piece starting there.
        assert_eq!(h.eval(0.0).tangent, Vec2::new(0.0, 1.0));
        assert!(h.eval(2.0 * r).curvature_per_m == 1.0 / r);
        // A query beyond the upper corner inside its normal cone.
        let cp = h.closest_point(Vec2::new(0.01, r + 0.01), None);
        assert_eq!(cp.corner, Some(1));
        assert!((cp.boundary.point - Vec2::new(0.0, r)).norm() <= 1e-16);
        assert_eq!(cp.boundary.curvature_per_m, 0.0);
        let t = cp.boundary.tangent;
        let s = core::f64::consts::FRAC_1_SQRT_2;
        assert!((t - Vec2::new(-s, s)).norm() <= 1e-15);
        assert!((cp.signed_distance_m - 0.01 * core::f64::consts::SQRT_2).abs() <= 1e-15);
        // Along the face normal at its end: the face, not the corner.
        let cp = h.closest_point(Vec2::new(0.02, r), None);
        assert_eq!(cp.corner, None);
        assert_eq!(cp.boundary.inward_normal, Vec2::new(-1.0, 0.0));
        assert!((cp.signed_distance_m - 0.02).abs() <= 1e-16);
    }

    #[test]
    fn flat_face_and_arc_queries() {
        let r = 0.05;
        let h = HalfDisk::new(r, 0.005).unwrap();
        let cp = h.closest_point(Vec2::new(0.03, 0.01), None);
        assert!((cp.boundary.point - Vec2::new(0.0, 0.01)).norm() <= 1e-17);
        assert_eq!(cp.boundary.curvature_per_m, 0.0);
        assert!((cp.signed_distance_m - 0.03).abs() <= 1e-16);
        let cp = h.closest_point(Vec2::new(-0.08, 0.0), None);
        assert!((cp.boundary.point - Vec2::new(-r, 0.0)).norm() <= 1e-16);
        assert!((cp.boundary.curvature_per_m - 1.0 / r).abs() <= 1e-12);
        // Inside: nearest is the face.
        let cp = h.closest_point(Vec2::new(-0.001, 0.0), None);
        assert!((cp.signed_distance_m + 0.001).abs() <= 1e-16);
    }

    #[test]
    fn constructor_errors_name_the_field() {
        let e = HalfDisk::new(-0.01, 0.0).unwrap_err();
        assert_eq!(e.to_string(), "radius_m: must be > 0, got -0.01");
        let e = HalfDisk::new(f64::NAN, 0.0).unwrap_err();
        assert!(matches!(
            e,
            ShapeError::NotFinite {
                field: "radius_m",
                ..
            }
        ));
        let e = HalfDisk::new(0.05, -0.001).unwrap_err();
        assert_eq!(
            e,
            ShapeError::Negative {
                field: "fillet_radius_m",
                value: -0.001
            }
        );
        assert_eq!(e.to_string(), "fillet_radius_m: must be >= 0, got -0.001");
        let e = HalfDisk::new(0.05, f64::INFINITY).unwrap_err();
        assert!(matches!(
            e,
            ShapeError::NotFinite {
                field: "fillet_radius_m",
                ..
            }
        ));
        let e = HalfDisk::new(0.05, 0.025).unwrap_err();
        assert_eq!(
            e,
            ShapeError::TooLarge {
                field: "fillet_radius_m",
                value: 0.025,
                max: 0.025
            }
        );
        assert_eq!(e.to_string(), "fillet_radius_m: must be < 0.025, got 0.025");
    }
}
