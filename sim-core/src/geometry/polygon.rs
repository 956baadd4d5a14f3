//! A strictly convex polygon whose vertices may be rounded by tangent circular fillets, parameterised by arc length from the end of vertex 0's fillet (the start of edge 0).

use super::ShapeError;
use super::error::{check_counter_clockwise, check_point_list};
use super::piecewise::{Piece, Piecewise, piecewise_convex_shape};
use crate::math::Vec2;

/// A convex polygon (vertices counter-clockwise, every vertex a strict left turn) with a fillet
/// radius per vertex (`0` = sharp corner), e.g. a trapezoid.
///
/// Parameter: arc length counter-clockwise from the start of edge 0 (the edge from vertex 0 to
/// vertex 1), i.e. from vertex 0 itself when it is sharp, else from the end of its fillet. The
/// boundary is edge 0, fillet 1, edge 1, …, edge n−1, fillet 0. Sharp corners are numbered in
/// vertex order among the sharp vertices (so a sharp vertex 0 is corner 0, at parameter 0).
/// Invariant: validated as described in [`RoundedPolygon::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct RoundedPolygon {
    vertices: Vec<Vec2>,
    fillet_radii_m: Vec<f64>,
    boundary: Piecewise,
}

impl RoundedPolygon {
    /// A polygon through `vertices` (m, object frame, counter-clockwise, at least 3, strictly
    /// convex, winding once) with `fillet_radii_m[i]` (m, finite, ≥ 0) at vertex `i`. Each edge
    /// must keep a positive straight part between the fillets at its ends.
    ///
    /// # Errors
    /// [`ShapeError::TooFewPoints`], [`ShapeError::NotFinitePoint`],
    /// [`ShapeError::RepeatedPoint`], [`ShapeError::Clockwise`], [`ShapeError::NonConvex`],
    /// [`ShapeError::SelfIntersecting`] (for `vertices`); [`ShapeError::LengthMismatch`],
    /// [`ShapeError::InvalidFillet`], [`ShapeError::FilletTooLarge`] (for `fillet_radii_m`).
    pub fn new(vertices: &[Vec2], fillet_radii_m: &[f64]) -> Result<Self, ShapeError> {
        const FIELD: &str = "vertices";
        check_point_list(FIELD, vertices, 3)?;
        let n = vertices.len();
        let vert = |i: usize| vertices.get(i % n).copied().unwrap_or(Vec2::ZERO);
        for i in 0..n {
            if vert(i) == vert(i + 1) {
                return Err(ShapeError::RepeatedPoint {
                    field: FIELD,
                    index: i,
                });
            }
        }
        check_counter_clockwise(FIELD, vertices)?;
        // Unit edge directions and lengths: edge i goes from vertex i to vertex i + 1.
        let edge = |i: usize| {
            let e = vert(i + 1) - vert(i);
            (e / e.norm(), e.norm())
        };
        let mut turning_rad = 0.0;
        let mut half_tan = Vec::with_capacity(n); // tan(φ_i / 2) at vertex i
        for i in 0..n {
            let (e_in, _) = edge(i + n - 1);
            let (e_out, _) = edge(i);
            let cross = e_in.cross(e_out);
            let dot = e_in.dot(e_out);
            if cross.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
                return Err(ShapeError::NonConvex {
                    field: FIELD,
                    vertex: i,
                });
            }
            turning_rad += libm::atan2(cross, dot);
            half_tan.push(cross / (1.0 + dot));
        }
        if (turning_rad - 2.0 * crate::math::PI).abs() > 1e-6 {
            return Err(ShapeError::SelfIntersecting {
                field: FIELD,
                turning_rad,
            });
        }
        if fillet_radii_m.len() != n {
            return Err(ShapeError::LengthMismatch {
                field: "fillet_radii_m",
                expected: n,
                got: fillet_radii_m.len(),
            });
        }
        let fillet = |i: usize| fillet_radii_m.get(i % n).copied().unwrap_or(0.0);
        let ht = |i: usize| half_tan.get(i % n).copied().unwrap_or(0.0);
        for (vertex, &value) in fillet_radii_m.iter().enumerate() {
            if !value.is_finite() || value < 0.0 {
                return Err(ShapeError::InvalidFillet {
                    field: "fillet_radii_m",
                    vertex,
                    value,
                });
            }
        }
        // Tangent length of the fillet at vertex i along both adjacent edges.
        let tan_len = |i: usize| fillet(i) * ht(i);
        // Each edge must keep a positive straight part; blame the larger fillet of an edge.
        for i in 0..n {
            if tan_len(i) + tan_len(i + 1) >= edge(i).1 {
                let vertex = if tan_len(i + 1) >= tan_len(i) {
                    (i + 1) % n
                } else {
                    i
                };
                let room_in = edge(vertex + n - 1).1 - tan_len(vertex + n - 1);
                let room_out = edge(vertex).1 - tan_len(vertex + 1);
                return Err(ShapeError::FilletTooLarge {
                    vertex,
                    fillet_radius_m: fillet(vertex),
                    max_m: room_in.min(room_out).max(0.0) / ht(vertex),
                });
            }
        }
        let mut pieces = Vec::with_capacity(2 * n);
        for i in 0..n {
            let (dir, len) = edge(i);
            let start = vert(i) + dir * tan_len(i);
            pieces.push((
                Piece::Line {
                    start,
                    dir,
                    len_m: len - tan_len(i) - tan_len(i + 1),
                },
                fillet(i) == 0.0,
            ));
            let f = fillet(i + 1);
            if f > 0.0 {
                let tangent_point = vert(i + 1) - dir * tan_len(i + 1);
                let centre = tangent_point + dir.perp() * f;
                let (next_dir, _) = edge(i + 1);
                let sweep_rad = libm::atan2(dir.cross(next_dir), dir.dot(next_dir));
                pieces.push((
                    Piece::Arc {
                        centre,
                        radius_m: f,
                        start_rad: (-dir.perp()).angle(),
                        sweep_rad,
                    },
                    false,
                ));
            }
        }
        Ok(Self {
            vertices: vertices.to_vec(),
            fillet_radii_m: fillet_radii_m.to_vec(),
            boundary: Piecewise::new(&pieces),
        })
    }

    /// The vertices (m), counter-clockwise.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// The fillet radius at each vertex (m); 0 for sharp corners.
    pub fn fillet_radii_m(&self) -> &[f64] {
        &self.fillet_radii_m
    }
}

piecewise_convex_shape!(RoundedPolygon);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ConvexShape;
    use crate::geometry::tests_common as common;
    use crate::math::PI;

    fn trapezoid() -> Vec<Vec2> {
        vec![
            Vec2::new(-0.04, -0.02),
            Vec2::new(0.04, -0.02),
            Vec2::new(0.02, 0.025),
            Vec2::new(-0.02, 0.025),
        ]
    }

    #[test]
    fn generic_properties() {
        let sharp = RoundedPolygon::new(&trapezoid(), &[0.0; 4]).unwrap();
        common::check_all(&sharp, &sharp.piecewise().joints());
        let mixed = RoundedPolygon::new(&trapezoid(), &[0.005, 0.0, 0.01, 0.002]).unwrap();
        common::check_all(&mixed, &mixed.piecewise().joints());
        let tri = [
            Vec2::new(0.0, -0.03),
            Vec2::new(0.05, 0.04),
            Vec2::new(-0.04, 0.01),
        ];
        let tri = RoundedPolygon::new(&tri, &[0.003, 0.003, 0.0]).unwrap();
        common::check_all(&tri, &tri.piecewise().joints());
    }

    #[test]
    fn perimeter_closed_form() {
        let v = trapezoid();
        let sharp = RoundedPolygon::new(&v, &[0.0; 4]).unwrap();
        let side = libm::sqrt(0.02 * 0.02 + 0.045 * 0.045);
        let edges = 0.08 + 0.04 + 2.0 * side;
        assert!((sharp.perimeter_m() - edges).abs() <= 1e-15);
        // Every fillet of radius f at exterior angle φ replaces 2 f tan(φ/2) by f φ.
        let f = 0.004;
        let round = RoundedPolygon::new(&v, &[f; 4]).unwrap();
        let bottom = libm::atan2(0.045, 0.02); // exterior angle at the bottom vertices
        let top = PI - bottom;
        let change = |phi: f64| f * phi - 2.0 * f * libm::tan(phi / 2.0);
        let expected = edges + 2.0 * change(bottom) + 2.0 * change(top);
        assert!(
            (round.perimeter_m() - expected).abs() <= 1e-15,
            "{}",
            round.perimeter_m()
        );
    }

    #[test]
    fn corners_numbered_among_sharp_vertices() {
        let p = RoundedPolygon::new(&trapezoid(), &[0.005, 0.0, 0.01, 0.0]).unwrap();
        let c = p.piecewise().corners();
        assert_eq!(c.len(), 2);
        assert!((c[0].point - trapezoid()[1]).norm() <= 1e-16);
        assert!((c[1].point - trapezoid()[3]).norm() <= 1e-16);
        let cp = p.closest_point(Vec2::new(0.05, -0.03), None);
        assert_eq!(cp.corner, Some(0));
        let cp = p.closest_point(Vec2::new(-0.03, 0.03), None);
        assert_eq!(cp.corner, Some(1));
        let sharp = RoundedPolygon::new(&trapezoid(), &[0.0; 4]).unwrap();
        let c = sharp.piecewise().corners();
        assert_eq!(c[0].param, 0.0);
        assert!((c[0].point - trapezoid()[0]).norm() <= 1e-16);
    }

    #[test]
    fn constructor_errors() {
        let v = trapezoid();
        let e = RoundedPolygon::new(&v, &[0.0, -1e-3, 0.0, 0.0]).unwrap_err();
        assert_eq!(
            e,
            ShapeError::InvalidFillet {
                field: "fillet_radii_m",
                vertex: 1,
                value: -1e-3
            }
        );
        let edited = |edit: fn(&mut Vec<Vec2>)| {
            let mut p = v.clone();
            edit(&mut p);
            p
        };
        let dent = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.2], [1.0, 1.0], [0.0, 1.0]];
        let star: Vec<Vec2> = (0..5)
            .map(|k| Vec2::from_angle(f64::from(k) * 4.0 * PI / 5.0))
            .collect();
        // Each message names the field (and the vertex) first, then the reason.
        let cases: [(Vec<Vec2>, &[f64], &str); 10] = [
            (
                v[..2].to_vec(),
                &[0.0; 2],
                "vertices: needs at least 3 points, got 2",
            ),
            (
                edited(|p| p[2].x = f64::NAN),
                &[0.0; 4],
                "vertices[2]: coordinates must be",
            ),
            (
                edited(|p| p[2] = p[1]),
                &[0.0; 4],
                "vertices[1]: repeats the next point",
            ),
            (
                v.iter().rev().copied().collect(),
                &[0.0; 4],
                "vertices: points are in clockwise",
            ),
            (
                dent.map(|[x, y]| Vec2::new(x, y)).to_vec(),
                &[0.0; 5],
                "vertices[2]: the polygon is not strictly convex",
            ),
            (star, &[0.0; 5], "vertices: the boundary turns by"),
            (
                v.clone(),
                &[0.0; 3],
                "fillet_radii_m: needs one entry per vertex (4), got 3",
            ),
            (
                v.clone(),
                &[0.0, -1e-3, 0.0, 0.0],
                "fillet_radii_m[1]: must be finite and >= 0",
            ),
            (
                v.clone(),
                &[0.0, 0.0, f64::NAN, 0.0],
                "fillet_radii_m[2]: must be finite and >= 0",
            ),
            (
                v.clone(),
                &[0.0, 0.0, 0.5, 0.0],
                "fillet_radii_m[2]: 0.5 m does not fit",
            ),
        ];
        for (vertices, fillets, says) in cases {
            let e = RoundedPolygon::new(&vertices, fillets).unwrap_err();
            assert!(e.to_string().starts_with(says), "{e}");
        }
        let e = RoundedPolygon::new(&v, &[0.0, 0.0, 0.5, 0.0]).unwrap_err();
        let ShapeError::FilletTooLarge {
            vertex,
            fillet_radius_m,
            max_m,
        } = e
        else {
            panic!("{e:?}");
        };
        assert_eq!((vertex, fillet_radius_m), (2, 0.5));
        assert!(max_m > 0.0 && max_m < 0.5);
        // Just below the bound is accepted.
        assert!(RoundedPolygon::new(&v, &[0.0, 0.0, 0.999 * max_m, 0.0]).is_ok());
    }
}
