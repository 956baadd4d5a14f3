//! A closed periodic C² cubic spline through user points (counter-clockwise, chord-length parameter), validated convex (curvature ≥ 0 checked exactly per span) and simple (total turning 2π).

use super::ShapeError;
use super::error::{check_counter_clockwise, check_point_list};
use super::support::{
    ArcTable, Samples, SmoothParam, interval_index, max_radius, smooth_convex_shape,
};
use crate::math::{PI, Vec2};

/// The field name used in errors.
const FIELD: &str = "points";
/// Minimum number of points.
const MIN_POINTS: usize = 5;
/// Coarse samples of the global closest-point search (at least this many in total).
const MIN_SAMPLES: usize = 256;

/// One span `S(u) = p + b u + c u² + d u³`, `u` in `[0, h)` measured from the span's knot.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Span {
    p: Vec2,
    b: Vec2,
    c: Vec2,
    d: Vec2,
}

impl Span {
    #[inline]
    fn derivs(&self, u: f64) -> (Vec2, Vec2, Vec2) {
        let point = self.p + (self.b + (self.c + self.d * u) * u) * u;
        let d1 = self.b + (self.c * 2.0 + self.d * (3.0 * u)) * u;
        let d2 = self.c * 2.0 + self.d * (6.0 * u);
        (point, d1, d2)
    }
}

/// The spline curve: knots (chord-length cumulative, `knots[0] = 0`, last = period) and spans.
#[derive(Clone, Debug, PartialEq)]
struct SplineCurve {
    knots: Vec<f64>,
    spans: Vec<Span>,
}

impl SmoothParam for SplineCurve {
    fn period(&self) -> f64 {
        self.knots.last().copied().unwrap_or(0.0)
    }

    fn derivs(&self, u: f64) -> (Vec2, Vec2, Vec2) {
        let j = interval_index(&self.knots, u);
        if let (Some(span), Some(&k)) = (self.spans.get(j), self.knots.get(j)) {
            span.derivs(u - k)
        } else {
            let nan = Vec2::new(f64::NAN, f64::NAN);
            (nan, nan, nan)
        }
    }
}

/// A smooth closed convex curve: the periodic cubic spline (C², chord-length parameterisation)
/// interpolating the given points.
///
/// Parameter: cumulative chord length `u` in `[0, L)` (`L` = the closed polygon's perimeter);
/// `u = 0` is the first point, point `i` sits at the sum of the first `i` chords. The parameter
/// is close to, but not, arc length. Invariant: at least 5 finite points, consecutive points
/// distinct, counter-clockwise, curvature ≥ 0 everywhere, total turning 2π.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothCurve {
    points: Vec<Vec2>,
    curve: SplineCurve,
    arc: ArcTable,
    samples: Samples,
    bounding_radius_m: f64,
}

impl SmoothCurve {
    /// The periodic cubic spline through `points` (m, object frame, counter-clockwise, at least
    /// 5; the curve closes from the last point back to the first, so do not repeat the first).
    ///
    /// # Errors
    /// [`ShapeError::TooFewPoints`], [`ShapeError::NotFinitePoint`],
    /// [`ShapeError::RepeatedPoint`], [`ShapeError::Clockwise`],
    /// [`ShapeError::NegativeCurvature`] (the spline is not convex somewhere) and
    /// [`ShapeError::SelfIntersecting`] (it turns by more than 2π), all for `points`.
    pub fn new(points: &[Vec2]) -> Result<Self, ShapeError> {
        check_point_list(FIELD, points, MIN_POINTS)?;
        let m = points.len();
        let pt = |i: usize| points.get(i % m).copied().unwrap_or(Vec2::ZERO);
        let chords: Vec<f64> = (0..m).map(|i| (pt(i + 1) - pt(i)).norm()).collect();
        let total: f64 = chords.iter().sum();
        if let Some(index) = chords
            .iter()
            .position(|&h| h.is_nan() || h <= 1e-12 * total)
        {
            return Err(ShapeError::RepeatedPoint {
                field: FIELD,
                index,
            });
        }
        check_counter_clockwise(FIELD, points)?;
        let h = |i: usize| chords.get(i % m).copied().unwrap_or(1.0);
        // Second derivatives M_i from the cyclic tridiagonal system
        // h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (Δ_i / h_i − Δ_{i-1} / h_{i-1}).
        let sub: Vec<f64> = (0..m).map(|i| h(i + m - 1)).collect();
        let diag: Vec<f64> = (0..m).map(|i| 2.0 * (h(i + m - 1) + h(i))).collect();
        let sup: Vec<f64> = (0..m).map(h).collect();
        let rhs: Vec<Vec2> = (0..m)
            .map(|i| ((pt(i + 1) - pt(i)) / h(i) - (pt(i) - pt(i + m - 1)) / h(i + m - 1)) * 6.0)
            .collect();
        let second = solve_cyclic(&sub, &diag, &sup, &rhs);
        let mm = |i: usize| second.get(i % m).copied().unwrap_or(Vec2::ZERO);
        let spans: Vec<Span> = (0..m)
            .map(|i| {
                let hi = h(i);
                Span {
                    p: pt(i),
                    b: (pt(i + 1) - pt(i)) / hi - (mm(i) * 2.0 + mm(i + 1)) * (hi / 6.0),
                    c: mm(i) * 0.5,
                    d: (mm(i + 1) - mm(i)) / (6.0 * hi),
                }
            })
            .collect();
        let mut knots = Vec::with_capacity(m + 1);
        let mut acc = 0.0;
        knots.push(0.0);
        for &c in &chords {
            acc += c;
            knots.push(acc);
        }
        // Convexity: cross(S', S'') = 2 b×c + 6 u b×d + 6 u² c×d must stay ≥ 0 on each span
        // (checked exactly at its minimum), and the tangent must not vanish.
        let kappa_tol = 1e-9 / total;
        for (i, s) in spans.iter().enumerate() {
            let hi = h(i);
            let (q0, q1, q2) = (
                2.0 * s.b.cross(s.c),
                6.0 * s.b.cross(s.d),
                6.0 * s.c.cross(s.d),
            );
            let quad = |u: f64| q0 + (q1 + q2 * u) * u;
            let mut min_cross = quad(0.0).min(quad(hi));
            if q2 > 0.0 {
                let u = -q1 / (2.0 * q2);
                if u > 0.0 && u < hi {
                    min_cross = min_cross.min(quad(u));
                }
            }
            // Dense speed check (the spline's speed is ≈ 1 for chord-length parameters).
            let min_speed = (0..=32)
                .map(|k| s.derivs(hi * f64::from(k) / 32.0).1.norm())
                .fold(f64::INFINITY, f64::min);
            if min_speed.is_nan()
                || min_speed <= 1e-6
                || min_cross < -kappa_tol * min_speed * min_speed * min_speed
            {
                return Err(ShapeError::NegativeCurvature {
                    field: FIELD,
                    span: i,
                });
            }
        }
        // Total turning of the tangent (monotone within spans since the curvature is ≥ 0).
        let mut turning_rad = 0.0;
        for (i, s) in spans.iter().enumerate() {
            let hi = h(i);
            let mut prev = s.derivs(0.0).1;
            for k in 1..=16 {
                let t = s.derivs(hi * f64::from(k) / 16.0).1;
                turning_rad += libm::atan2(prev.cross(t), prev.dot(t));
                prev = t;
            }
        }
        if (turning_rad - 2.0 * PI).abs() > 1e-6 {
            return Err(ShapeError::SelfIntersecting {
                field: FIELD,
                turning_rad,
            });
        }
        let curve = SplineCurve { knots, spans };
        let per_span = MIN_SAMPLES.div_ceil(m).max(8);
        let mut samples = Vec::with_capacity(per_span * m);
        for w in curve.knots.windows(2) {
            for k in 0..per_span {
                let u = w[0] + (w[1] - w[0]) * (k as f64) / (per_span as f64);
                samples.push((u, curve.derivs(u).0));
            }
        }
        let samples = Samples::new(samples);
        let arc = ArcTable::new(&curve.knots, &|u| curve.speed(u));
        let bounding_radius_m = max_radius(&curve, &samples);
        Ok(Self {
            points: points.to_vec(),
            curve,
            arc,
            samples,
            bounding_radius_m,
        })
    }

    /// The interpolated points (m).
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// The parameter of each point (cumulative chord length, m), `points().len()` entries.
    pub fn point_params(&self) -> &[f64] {
        let n = self.curve.knots.len().saturating_sub(1);
        self.curve.knots.get(..n).unwrap_or(&[])
    }
}

/// Solves the cyclic tridiagonal system `sub[i] x[i-1] + diag[i] x[i] + sup[i] x[i+1] = rhs[i]`
/// (indices mod n, n ≥ 3, diagonally dominant) by Sherman–Morrison on the Thomas algorithm.
fn solve_cyclic(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[Vec2]) -> Vec<Vec2> {
    let n = diag.len();
    let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
    let gamma = -at(diag, 0);
    let corner_bl = at(sup, n - 1); // A[n-1][0]
    let corner_tr = at(sub, 0); // A[0][n-1]
    let mut d: Vec<f64> = diag.to_vec();
    if let Some(x) = d.first_mut() {
        *x -= gamma;
    }
    if let Some(x) = d.last_mut() {
        *x -= corner_bl * corner_tr / gamma;
    }
    let y = thomas(sub, &d, sup, rhs);
    let mut u = vec![Vec2::ZERO; n];
    if let Some(x) = u.first_mut() {
        *x = Vec2::new(gamma, gamma);
    }
    if let Some(x) = u.last_mut() {
        *x = Vec2::new(corner_bl, corner_bl);
    }
    let z = thomas(sub, &d, sup, &u);
    // v = (1, 0, …, 0, corner_tr / gamma); per coordinate: x = y − (v·y)/(1 + v·z) z.
    let vdot = |w: &[Vec2]| {
        let first = w.first().copied().unwrap_or(Vec2::ZERO);
        let last = w.last().copied().unwrap_or(Vec2::ZERO);
        first + last * (corner_tr / gamma)
    };
    let (vy, vz) = (vdot(&y), vdot(&z));
    let fx = vy.x / (1.0 + vz.x);
    let fy = vy.y / (1.0 + vz.y);
    y.iter()
        .zip(&z)
        .map(|(yi, zi)| Vec2::new(yi.x - fx * zi.x, yi.y - fy * zi.y))
        .collect()
}

/// The Thomas algorithm for a (non-cyclic) tridiagonal system with vector right-hand sides.
fn thomas(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[Vec2]) -> Vec<Vec2> {
    let n = diag.len();
    let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
    let mut c_prime = vec![0.0; n];
    let mut d_prime = vec![Vec2::ZERO; n];
    let mut prev_c = 0.0;
    let mut prev_d = Vec2::ZERO;
    for i in 0..n {
        let a = if i == 0 { 0.0 } else { at(sub, i) };
        let denom = at(diag, i) - a * prev_c;
        prev_c = at(sup, i) / denom;
        prev_d = (rhs.get(i).copied().unwrap_or(Vec2::ZERO) - prev_d * a) / denom;
        if let (Some(c), Some(d)) = (c_prime.get_mut(i), d_prime.get_mut(i)) {
            *c = prev_c;
            *d = prev_d;
        }
    }
    let mut x = vec![Vec2::ZERO; n];
    let mut next = Vec2::ZERO;
    for i in (0..n).rev() {
        let cp = if i + 1 == n { 0.0 } else { at(&c_prime, i) };
        next = d_prime.get(i).copied().unwrap_or(Vec2::ZERO) - next * cp;
        if let Some(xi) = x.get_mut(i) {
            *xi = next;
        }
    }
    x
}

smooth_convex_shape!(SmoothCurve, |s| s.bounding_radius_m);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ConvexShape;
    use crate::geometry::support::reduce;
    use crate::geometry::tests_common as common;

    fn ring(n: u32, a: f64, b: f64) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let t = 2.0 * PI * f64::from(k) / f64::from(n);
                Vec2::new(a * libm::cos(t), b * libm::sin(t))
            })
            .collect()
    }

    #[test]
    fn generic_properties() {
        common::check_all(&SmoothCurve::new(&ring(7, 0.05, 0.03)).unwrap(), &[]);
        let egg = [
            Vec2::new(0.05, 0.0),
            Vec2::new(0.03, 0.03),
            Vec2::new(-0.01, 0.035),
            Vec2::new(-0.04, 0.015),
            Vec2::new(-0.04, -0.015),
            Vec2::new(-0.01, -0.03),
            Vec2::new(0.03, -0.025),
        ];
        common::check_all(&SmoothCurve::new(&egg).unwrap(), &[]);
    }

    #[test]
    fn interpolates_points_and_is_c2() {
        let pts = ring(9, 0.05, 0.03);
        let s = SmoothCurve::new(&pts).unwrap();
        for (p, &u) in pts.iter().zip(s.point_params()) {
            assert!((s.eval(u).point - *p).norm() <= 1e-15);
            let (l, r) = (
                s.curve.derivs(reduce(u - 1e-12, s.period())),
                s.curve.derivs(u),
            );
            assert!((l.1 - r.1).norm() <= 1e-9, "C1 at {u}");
            assert!((l.2 - r.2).norm() <= 1e-7 * r.2.norm(), "C2 at {u}");
        }
    }

    #[test]
    fn many_points_on_circle_approximate_it() {
        // Interpolation error of a cubic spline is O(h⁴) (its curvature O(h²)): bounds measured
        // at 64 points, 16× (4×) smaller at 128.
        let r = 0.04;
        for (n, shrink) in [(64, 1.0), (128, 1.0 / 16.0)] {
            let s = SmoothCurve::new(&ring(n, r, r)).unwrap();
            let (mut worst_k, mut worst_r) = (0.0_f64, 0.0_f64);
            for i in 0..200 {
                let b = s.eval(f64::from(i) * s.period() / 200.0);
                worst_k = worst_k.max((b.curvature_per_m * r - 1.0).abs());
                worst_r = worst_r.max((b.point.norm() - r).abs() / r);
            }
            let perim = (s.perimeter_m() - 2.0 * PI * r).abs() / (2.0 * PI * r);
            assert!(perim <= 2e-7 * shrink, "{n}: perimeter {perim:e}");
            assert!(
                worst_k <= 1.2e-3 * libm::sqrt(shrink),
                "{n}: curvature {worst_k:e}"
            );
            assert!(worst_r <= 3.5e-7 * shrink, "{n}: radius {worst_r:e}");
        }
    }

    #[test]
    fn constructor_errors() {
        let pts = ring(6, 0.05, 0.03);
        let e = SmoothCurve::new(&pts[..4]).unwrap_err();
        assert_eq!(
            e,
            ShapeError::TooFewPoints {
                field: "points",
                needed: 5,
                got: 4
            }
        );
        let edited = |edit: fn(&mut Vec<Vec2>)| {
            let mut p = pts.clone();
            edit(&mut p);
            p
        };
        // A dent: one point pushed inward.
        let mut dent = ring(8, 0.05, 0.05);
        dent[2] = dent[2] * 0.6;
        // A square's corners and edge midpoints: the spline overshoots and is not convex.
        let square = [
            [-1.0, -1.0],
            [0.0, -1.0],
            [1.0, -1.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [-1.0, 1.0],
            [-1.0, 0.0],
        ]
        .map(|[x, y]| Vec2::new(x, y));
        // Twice round a circle (a double loop): every turn is a left turn, total 4π.
        let double: Vec<Vec2> = (0..11)
            .map(|k| Vec2::from_angle(4.0 * PI * f64::from(k) / 11.0) * 0.05)
            .collect();
        let e = SmoothCurve::new(&double).unwrap_err();
        assert!(e.to_string().ends_with("it is self-intersecting"), "{e}");
        // Each message names the field (and the point) first, then the reason.
        let cases: [(Vec<Vec2>, &str); 8] = [
            (pts[..4].to_vec(), "points: needs at least 5 points, got 4"),
            (
                edited(|p| p[3].y = f64::INFINITY),
                "points[3]: coordinates must be finite",
            ),
            (
                edited(|p| p.insert(2, p[2])),
                "points[2]: repeats the next point",
            ),
            (
                edited(|p| p.push(p[0])),
                "points[6]: repeats the next point",
            ),
            (
                pts.iter().rev().copied().collect(),
                "points: points are in clockwise order",
            ),
            (
                dent,
                "points: the spline's curvature becomes negative in span",
            ),
            (
                square.to_vec(),
                "points: the spline's curvature becomes negative",
            ),
            (double, "points: the boundary turns by"),
        ];
        for (points, says) in cases {
            let e = SmoothCurve::new(&points).unwrap_err();
            assert!(e.to_string().starts_with(says), "{e}");
        }
    }
}
