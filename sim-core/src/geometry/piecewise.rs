//! Closed boundaries made of straight segments and circular arcs, parameterised by arc length from 0; analytic evaluation and closest point, sharp corners where consecutive tangents differ.

use super::support::{interval_index, reduce};
use super::{BoundaryPoint, ClosestPoint};
use crate::math::{PI, Vec2, wrap_angle};

/// One piece of a piecewise boundary, traversed counter-clockwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Piece {
    /// A straight segment from `start` along the unit `dir` for `len_m`.
    Line {
        /// Start point (m).
        start: Vec2,
        /// Unit direction (the tangent).
        dir: Vec2,
        /// Length (m), > 0.
        len_m: f64,
    },
    /// A counter-clockwise circular arc.
    Arc {
        /// Centre (m).
        centre: Vec2,
        /// Radius (m), > 0.
        radius_m: f64,
        /// Angle of the start point seen from the centre (rad).
        start_rad: f64,
        /// Swept angle (rad), in `(0, 2π)`.
        sweep_rad: f64,
    },
}

impl Piece {
    /// Length of the piece (m).
    pub(crate) fn len_m(&self) -> f64 {
        match *self {
            Piece::Line { len_m, .. } => len_m,
            Piece::Arc {
                radius_m,
                sweep_rad,
                ..
            } => radius_m * sweep_rad,
        }
    }

    /// Geometry at arc length `s` from the piece's start.
    fn eval(&self, s: f64) -> BoundaryPoint {
        match *self {
            Piece::Line { start, dir, .. } => BoundaryPoint {
                point: start + dir * s,
                tangent: dir,
                inward_normal: dir.perp(),
                curvature_per_m: 0.0,
            },
            Piece::Arc {
                centre,
                radius_m,
                start_rad,
                ..
            } => arc_point(centre, radius_m, Vec2::from_angle(start_rad + s / radius_m)),
        }
    }

    /// The same piece moved by `offset` (m).
    fn translated(self, offset: Vec2) -> Self {
        match self {
            Piece::Line { start, dir, len_m } => Piece::Line {
                start: start + offset,
                dir,
                len_m,
            },
            Piece::Arc {
                centre,
                radius_m,
                start_rad,
                sweep_rad,
            } => Piece::Arc {
                centre: centre + offset,
                radius_m,
                start_rad,
                sweep_rad,
            },
        }
    }

    /// Unit tangent at the start.
    fn start_tangent(&self) -> Vec2 {
        self.eval(0.0).tangent
    }

    /// Unit tangent at the end.
    fn end_tangent(&self) -> Vec2 {
        self.eval(self.len_m()).tangent
    }
}

/// The geometry at the point of a ccw arc in the unit direction `radial` from its centre.
#[inline]
fn arc_point(centre: Vec2, radius_m: f64, radial: Vec2) -> BoundaryPoint {
    BoundaryPoint {
        point: centre + radial * radius_m,
        tangent: radial.perp(),
        inward_normal: -radial,
        curvature_per_m: 1.0 / radius_m,
    }
}

/// Precomputed data of one piece for the closest-point search.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PieceData {
    piece: Piece,
    /// Arc-length parameter of the start.
    start_param: f64,
    start_point: Vec2,
    end_point: Vec2,
    /// For arcs: unit radial directions of the start and end points.
    start_radial: Vec2,
    end_radial: Vec2,
    /// For arcs: the curvature `1/radius` and the swept angle `len/radius`, as the search
    /// would compute them (precomputed: two divisions fewer per query); 0 for lines.
    curvature_per_m: f64,
    sweep_from_len_rad: f64,
    /// Angle of the inward normal: of a line's, constant; of an arc's, at its start
    /// (`start_rad + π`, wrapped), so that the normal's angle needs no `atan2`.
    normal_angle_rad: f64,
    /// Corner index at the start of this piece, when that joint is sharp.
    start_corner: Option<usize>,
}

/// A sharp corner (tangent discontinuity) of the boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Corner {
    /// Parameter of the corner (start of the piece after it).
    pub(crate) param: f64,
    /// The corner point (m).
    pub(crate) point: Vec2,
    /// Unit tangent of the piece ending at the corner.
    pub(crate) tangent_in: Vec2,
    /// Unit tangent of the piece starting at the corner.
    pub(crate) tangent_out: Vec2,
}

/// A closed piecewise line/arc boundary. Invariant: at least one piece, pieces consecutive
/// (end point of one = start point of the next, to rounding), tangents continuous except at
/// `corners`, parameter = arc length from the start of piece 0.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Piecewise {
    pieces: Vec<PieceData>,
    /// Start parameters of the pieces followed by the perimeter (for interval lookup).
    breaks: Vec<f64>,
    corners: Vec<Corner>,
    perimeter_m: f64,
    bounding_radius_m: f64,
}

impl Piecewise {
    /// Builds the boundary from consecutive pieces; `sharp[i]` says whether the joint at the
    /// start of piece `i` is a sharp corner. Corners are numbered in piece order.
    pub(crate) fn new(pieces: &[(Piece, bool)]) -> Self {
        let n = pieces.len();
        let mut data = Vec::with_capacity(n);
        let mut breaks = Vec::with_capacity(n + 1);
        let mut corners = Vec::new();
        let mut s = 0.0;
        for (i, &(piece, sharp)) in pieces.iter().enumerate() {
            let prev = pieces.get((i + n - 1) % n).map_or(piece, |p| p.0);
            let start_corner = if sharp {
                corners.push(Corner {
                    param: s,
                    point: piece.eval(0.0).point,
                    tangent_in: prev.end_tangent(),
                    tangent_out: piece.start_tangent(),
                });
                Some(corners.len() - 1)
            } else {
                None
            };
            let (start_radial, end_radial, curvature_per_m, sweep_from_len_rad, normal_angle_rad) =
                match piece {
                    Piece::Arc {
                        radius_m,
                        start_rad,
                        sweep_rad,
                        ..
                    } => (
                        Vec2::from_angle(start_rad),
                        Vec2::from_angle(start_rad + sweep_rad),
                        1.0 / radius_m,
                        piece.len_m() / radius_m,
                        wrap_angle(start_rad + PI),
                    ),
                    Piece::Line { dir, .. } => {
                        (Vec2::ZERO, Vec2::ZERO, 0.0, 0.0, dir.perp().angle())
                    }
                };
            data.push(PieceData {
                piece,
                start_param: s,
                start_point: piece.eval(0.0).point,
                end_point: piece.eval(piece.len_m()).point,
                start_radial,
                end_radial,
                curvature_per_m,
                sweep_from_len_rad,
                normal_angle_rad,
                start_corner,
            });
            breaks.push(s);
            s += piece.len_m();
        }
        breaks.push(s);
        let bounding_radius_m = data.iter().map(farthest_from_origin).fold(0.0, f64::max);
        Self {
            pieces: data,
            breaks,
            corners,
            perimeter_m: s,
            bounding_radius_m,
        }
    }

    /// The perimeter (m), also the period.
    pub(crate) fn perimeter_m(&self) -> f64 {
        self.perimeter_m
    }

    /// The largest distance from the origin to the boundary (m).
    pub(crate) fn bounding_radius_m(&self) -> f64 {
        self.bounding_radius_m
    }

    /// The same boundary moved by `offset` (m): same parameter, same corners.
    pub(crate) fn translated(&self, offset: Vec2) -> Self {
        let pieces: Vec<(Piece, bool)> = self
            .pieces
            .iter()
            .map(|p| (p.piece.translated(offset), p.start_corner.is_some()))
            .collect();
        Self::new(&pieces)
    }

    /// The area moments of the enclosed region: Green's theorem piece by piece, four
    /// Gauss–Legendre panels per piece (exact for lines, to rounding for arcs).
    pub(crate) fn area_moments(&self) -> super::AreaMoments {
        let mut sums = super::moments::GreenSums::default();
        for p in &self.pieces {
            sums.add(0.0, p.piece.len_m(), 4, &|s| {
                let b = p.piece.eval(s);
                (b.point, b.tangent)
            });
        }
        sums.finish()
    }

    /// The parameters where pieces start (the joints), in increasing order.
    #[cfg(test)]
    pub(crate) fn joints(&self) -> Vec<f64> {
        self.pieces.iter().map(|p| p.start_param).collect()
    }

    /// The sharp corners, in increasing parameter order.
    #[cfg(test)]
    pub(crate) fn corners(&self) -> &[Corner] {
        &self.corners
    }

    /// Geometry at `param` (reduced modulo the perimeter; right-continuous at joints).
    pub(crate) fn eval(&self, param: f64) -> BoundaryPoint {
        let s = reduce(param, self.perimeter_m);
        let j = interval_index(&self.breaks, s);
        match self.pieces.get(j) {
            Some(p) => p.piece.eval(s - p.start_param),
            None => nan_boundary(),
        }
    }

    /// The closest boundary point to `q`: corners' open normal cones first, then the nearest
    /// point of every piece (analytic, no sampling).
    pub(crate) fn closest_point(&self, q: Vec2) -> ClosestPoint {
        self.closest_point_and_normal_angle(q).0
    }

    /// [`Self::closest_point`] and the angle of its inward normal (rad): from the piece's
    /// precomputed angle on a line or an arc, by `atan2` at corners and piece ends.
    pub(crate) fn closest_point_and_normal_angle(&self, q: Vec2) -> (ClosestPoint, f64) {
        // 1. Sharp corners: the query strictly inside a corner's normal cone.
        for (k, c) in self.corners.iter().enumerate() {
            let v = q - c.point;
            if v.dot(c.tangent_in) > 0.0 && v.dot(c.tangent_out) < 0.0 {
                let mean = c.tangent_in + c.tangent_out;
                let tangent = mean / mean.norm();
                let inward_normal = tangent.perp();
                let closest = ClosestPoint {
                    param: c.param,
                    boundary: BoundaryPoint {
                        point: c.point,
                        tangent,
                        inward_normal,
                        curvature_per_m: 0.0,
                    },
                    signed_distance_m: v.norm(),
                    corner: Some(k),
                };
                return (closest, inward_normal.angle());
            }
        }
        // 2. The nearest point of every piece; keep the best.
        let mut best = (f64::INFINITY, 0_usize, Hit::Start);
        for (i, p) in self.pieces.iter().enumerate() {
            let (d2, hit) = nearest_on_piece(p, q);
            if d2 < best.0 {
                best = (d2, i, hit);
            }
        }
        let (_, i, hit) = best;
        let Some(p) = self.pieces.get(i) else {
            let closest = ClosestPoint {
                param: f64::NAN,
                boundary: nan_boundary(),
                signed_distance_m: f64::NAN,
                corner: None,
            };
            return (closest, f64::NAN);
        };
        let endpoint = |b: BoundaryPoint| {
            let offset = q - b.point;
            let distance = offset.norm();
            (
                b,
                if offset.dot(b.inward_normal) > 0.0 {
                    -distance
                } else {
                    distance
                },
            )
        };
        let (local_s, (boundary, signed_distance_m), normal_angle) = match (p.piece, hit) {
            (Piece::Line { start, dir, .. }, Hit::Interior(t)) => (
                t,
                (
                    BoundaryPoint {
                        point: start + dir * t,
                        tangent: dir,
                        inward_normal: dir.perp(),
                        curvature_per_m: 0.0,
                    },
                    // Positive when q is on the outer side (−dir.perp()).
                    (q - start).cross(dir),
                ),
                p.normal_angle_rad,
            ),
            (
                Piece::Arc {
                    centre, radius_m, ..
                },
                Hit::Interior(centre_dist_m),
            ) => {
                let radial = (q - centre) / centre_dist_m;
                let mut angle = crate::inline_libm::atan2(
                    p.start_radial.cross(radial),
                    p.start_radial.dot(radial),
                );
                // Negative angles just before the start (rounding of the range test) clamp to
                // the start; only the far side of the gap wraps round.
                if angle < -(crate::math::PI - 0.5 * p.sweep_from_len_rad) {
                    angle += 2.0 * crate::math::PI;
                }
                let s = (angle * radius_m).clamp(0.0, p.piece.len_m());
                (
                    s,
                    (
                        BoundaryPoint {
                            point: centre + radial * radius_m,
                            tangent: radial.perp(),
                            inward_normal: -radial,
                            curvature_per_m: p.curvature_per_m,
                        },
                        centre_dist_m - radius_m,
                    ),
                    // The inward normal −radial turned by `angle` from the start's.
                    wrap_angle(p.normal_angle_rad + angle),
                )
            }
            (_, Hit::Start) => {
                let (b, d) = endpoint(self.endpoint_geometry(i, true, q));
                (0.0, (b, d), b.inward_normal.angle())
            }
            (_, Hit::End) => {
                let (b, d) = endpoint(self.endpoint_geometry(i, false, q));
                (p.piece.len_m(), (b, d), b.inward_normal.angle())
            }
        };
        let s = p.start_param + local_s;
        let closest = ClosestPoint {
            param: if s >= self.perimeter_m || s < 0.0 {
                0.0
            } else {
                s
            },
            boundary,
            signed_distance_m,
            corner: None,
        };
        (closest, normal_angle)
    }

    /// Geometry at the start (or end) of piece `i` seen from `q`. At a sharp corner (not in its
    /// open normal cone) the tangent is that of the adjacent piece whose normal line holds `q`.
    fn endpoint_geometry(&self, i: usize, at_start: bool, q: Vec2) -> BoundaryPoint {
        let n = self.pieces.len();
        let (before, after) = if at_start {
            ((i + n - 1) % n, i)
        } else {
            (i, (i + 1) % n)
        };
        let (Some(pb), Some(pa)) = (self.pieces.get(before), self.pieces.get(after)) else {
            return nan_boundary();
        };
        let outgoing = pa.piece.eval(0.0);
        let Some(k) = pa.start_corner else {
            return outgoing;
        };
        let Some(c) = self.corners.get(k) else {
            return outgoing;
        };
        let v = q - c.point;
        if v.dot(c.tangent_in).abs() <= v.dot(c.tangent_out).abs() {
            let mut incoming = pb.piece.eval(pb.piece.len_m());
            incoming.point = c.point;
            incoming
        } else {
            outgoing
        }
    }
}

/// Where on a piece the nearest point lies.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hit {
    /// The start point.
    Start,
    /// The end point.
    End,
    /// An interior point: for lines the arc length from the start, for arcs the distance of
    /// the query from the centre (m).
    Interior(f64),
}

/// Squared distance from `q` to the piece and where the nearest point lies.
#[inline]
fn nearest_on_piece(p: &PieceData, q: Vec2) -> (f64, Hit) {
    match p.piece {
        Piece::Line { start, dir, len_m } => {
            let t = (q - start).dot(dir);
            if t <= 0.0 {
                ((q - p.start_point).norm_squared(), Hit::Start)
            } else if t >= len_m {
                ((q - p.end_point).norm_squared(), Hit::End)
            } else {
                let off = (q - start).cross(dir);
                (off * off, Hit::Interior(t))
            }
        }
        Piece::Arc {
            centre,
            radius_m,
            sweep_rad,
            ..
        } => {
            let d = q - centre;
            let in_range = if sweep_rad <= crate::math::PI {
                p.start_radial.cross(d) >= 0.0 && d.cross(p.end_radial) >= 0.0
            } else {
                !(p.end_radial.cross(d) > 0.0 && d.cross(p.start_radial) > 0.0)
            };
            let dn = if in_range { d.norm() } else { 0.0 };
            if dn > 0.0 {
                let gap = dn - radius_m;
                (gap * gap, Hit::Interior(dn))
            } else {
                let ds = (q - p.start_point).norm_squared();
                let de = (q - p.end_point).norm_squared();
                if ds <= de {
                    (ds, Hit::Start)
                } else {
                    (de, Hit::End)
                }
            }
        }
    }
}

/// The largest distance from the origin to a point of the piece.
fn farthest_from_origin(p: &PieceData) -> f64 {
    let ends = p.start_point.norm().max(p.end_point.norm());
    match p.piece {
        Piece::Line { .. } => ends,
        Piece::Arc {
            centre,
            radius_m,
            sweep_rad,
            ..
        } => {
            let cn = centre.norm();
            if cn == 0.0 {
                return radius_m;
            }
            let d = centre / cn;
            let in_range = if sweep_rad <= crate::math::PI {
                p.start_radial.cross(d) >= 0.0 && d.cross(p.end_radial) >= 0.0
            } else {
                !(p.end_radial.cross(d) > 0.0 && d.cross(p.start_radial) > 0.0)
            };
            if in_range {
                ends.max(cn + radius_m)
            } else {
                ends
            }
        }
    }
}

/// A boundary point made of NaNs (for non-finite input).
pub(crate) fn nan_boundary() -> BoundaryPoint {
    let nan = Vec2::new(f64::NAN, f64::NAN);
    BoundaryPoint {
        point: nan,
        tangent: nan,
        inward_normal: nan,
        curvature_per_m: f64::NAN,
    }
}

/// Implements [`ConvexShape`](super::ConvexShape) for a shape whose boundary is the
/// [`Piecewise`] in its field `boundary`: the parameter is arc length (period = perimeter), and
/// the closest point is analytic (corners' normal cones, then the nearest point of every line
/// and arc), so the hint is not needed. Tests reach the boundary through `piecewise()`.
macro_rules! piecewise_convex_shape {
    ($shape:ty) => {
        const _: () = {
            use $crate::geometry::support::unwrap_arc_length;
            use $crate::geometry::{BoundaryPoint, ClosestPoint, ConvexShape};
            use $crate::math::Vec2;

            impl $shape {
                #[cfg(test)]
                pub(crate) fn piecewise(&self) -> &$crate::geometry::piecewise::Piecewise {
                    &self.boundary
                }
            }

            impl ConvexShape for $shape {
                fn period(&self) -> f64 {
                    self.boundary.perimeter_m()
                }

                fn eval(&self, param: f64) -> BoundaryPoint {
                    self.boundary.eval(param)
                }

                fn arc_length(&self, param: f64) -> f64 {
                    let p = self.boundary.perimeter_m();
                    unwrap_arc_length(param, p, p, |s| s)
                }

                fn perimeter_m(&self) -> f64 {
                    self.boundary.perimeter_m()
                }

                fn closest_point(&self, query: Vec2, _hint: Option<f64>) -> ClosestPoint {
                    self.boundary.closest_point(query)
                }

                fn closest_point_and_normal_angle(
                    &self,
                    query: Vec2,
                    _hint: Option<f64>,
                ) -> (ClosestPoint, f64) {
                    self.boundary.closest_point_and_normal_angle(query)
                }

                fn bounding_radius_m(&self) -> f64 {
                    self.boundary.bounding_radius_m()
                }

                fn area_moments(&self) -> $crate::geometry::AreaMoments {
                    self.boundary.area_moments()
                }
            }
        };
    };
}
pub(crate) use piecewise_convex_shape;
