//! Shape-independent property checks shared by every shape's tests (closest point against brute force, frame, curvature and arc length against finite differences).

use super::ConvexShape;
use crate::math::{PI, Vec2};

/// Runs every shared check. `joints` are the parameters where the geometry is not smooth (piece
/// boundaries: the curvature or tangent jumps); finite-difference checks avoid them.
pub(crate) fn check_all(shape: &dyn ConvexShape, joints: &[f64]) {
    check_frame(shape);
    check_derivatives(shape, joints);
    check_arc_length(shape, joints);
    check_closest_on_normals(shape, joints);
    check_closest_on_rings(shape);
    check_inside(shape);
    check_no_panic(shape);
}

/// Circular distance between two parameters.
fn param_gap(shape: &dyn ConvexShape, a: f64, b: f64) -> f64 {
    let p = shape.period();
    let d = libm::fmod((a - b).abs(), p);
    d.min(p - d)
}

/// Tangent and normal are unit, perpendicular, `n = t.perp()`, curvature ≥ 0, and the
/// parameter is periodic.
fn check_frame(shape: &dyn ConvexShape) {
    let p = shape.period();
    for i in 0..600 {
        let u = -p + 3.0 * p * f64::from(i) / 600.0 + 1e-3 * p;
        let b = shape.eval(u);
        assert!(
            (b.tangent.norm() - 1.0).abs() <= 1e-12,
            "tangent not unit at {u}"
        );
        assert!(
            (b.inward_normal.norm() - 1.0).abs() <= 1e-12,
            "normal not unit at {u}"
        );
        assert!(b.tangent.dot(b.inward_normal).abs() <= 1e-12);
        assert_eq!(b.inward_normal, b.tangent.perp());
        assert!(b.curvature_per_m >= 0.0 && b.curvature_per_m.is_finite());
        let again = shape.eval(u + p);
        let scale = shape.bounding_radius_m();
        assert!(
            (again.point - b.point).norm() <= 1e-12 * scale,
            "not periodic at {u}"
        );
        assert!(
            b.point.norm() <= scale * (1.0 + 1e-12),
            "outside bounding radius at {u}"
        );
    }
}

/// Curvature against the central difference of the tangent angle w.r.t. arc length, and the
/// tangent against the central difference of the point.
fn check_derivatives(shape: &dyn ConvexShape, joints: &[f64]) {
    let p = shape.period();
    let h = 2e-6 * p;
    for i in 0..400 {
        let u = p * (f64::from(i) + 0.37) / 400.0;
        if joints.iter().any(|&j| param_gap(shape, u, j) < 4.0 * h) {
            continue;
        }
        let (lo, mid, hi) = (shape.eval(u - h), shape.eval(u), shape.eval(u + h));
        let ds = shape.arc_length(u + h) - shape.arc_length(u - h);
        assert!(ds > 0.0);
        let dpsi = libm::atan2(lo.tangent.cross(hi.tangent), lo.tangent.dot(hi.tangent));
        let fd = dpsi / ds;
        let k = mid.curvature_per_m;
        assert!(
            (fd - k).abs() <= 1e-5 * k.abs() || (fd - k).abs() <= 1e-6,
            "curvature at {u}: {k} vs finite difference {fd}"
        );
        let dp = (hi.point - lo.point) / ds;
        assert!(
            (dp - mid.tangent).norm() <= 1e-7,
            "dp/ds at {u}: {dp:?} vs {:?}",
            mid.tangent
        );
    }
}

/// Sum of chords between `a` and `b` with `n` equal parameter steps.
fn chord_sum(shape: &dyn ConvexShape, a: f64, b: f64, n: u32) -> f64 {
    let mut prev = shape.eval(a).point;
    let mut sum = 0.0;
    for k in 1..=n {
        // The last point is approached from the left (the piece ending at `b`).
        let u = if k == n {
            b - 1e-15 * (b - a)
        } else {
            a + (b - a) * f64::from(k) / f64::from(n)
        };
        let cur = shape.eval(u).point;
        sum += (cur - prev).norm();
        prev = cur;
    }
    sum
}

/// Arc length against Richardson-extrapolated chord sums, periodicity and monotonicity.
fn check_arc_length(shape: &dyn ConvexShape, joints: &[f64]) {
    let p = shape.period();
    let perim = shape.perimeter_m();
    assert!(shape.arc_length(0.0) == 0.0);
    assert!((shape.arc_length(p) - perim).abs() <= 1e-12 * perim);
    assert!((shape.arc_length(-p) + perim).abs() <= 1e-12 * perim);
    assert!(
        (shape.arc_length(p + 0.3 * p) - perim - shape.arc_length(0.3 * p)).abs() <= 1e-12 * perim
    );
    let mut breaks: Vec<f64> = joints.to_vec();
    breaks.retain(|&j| j > 0.0 && j < p);
    breaks.insert(0, 0.0);
    // Intermediate checkpoints so the comparison is not only at joints.
    for k in 1..8 {
        breaks.push(p * f64::from(k) / 8.0 + 1e-3 * p);
    }
    breaks.sort_by(f64::total_cmp);
    breaks.push(p);
    let mut cumulative = 0.0;
    let mut last = 0.0_f64;
    for w in breaks.windows(2) {
        if w[1] - w[0] <= 1e-12 * p {
            continue;
        }
        let n = 4000;
        let coarse = chord_sum(shape, w[0], w[1], n);
        let fine = chord_sum(shape, w[0], w[1], 2 * n);
        cumulative += (4.0 * fine - coarse) / 3.0;
        let s = if w[1] >= p {
            perim
        } else {
            shape.arc_length(w[1])
        };
        assert!(
            (s - cumulative).abs() <= 1e-9 * perim,
            "arc length at {}: {s} vs chords {cumulative}",
            w[1]
        );
        assert!(s > last, "arc length not increasing");
        last = s;
    }
}

/// Whether `q` is (within rounding) in the normal cone of the corner at `param`.
fn in_corner_cone(shape: &dyn ConvexShape, param: f64, point: Vec2, q: Vec2) -> bool {
    let p = shape.period();
    let t_out = shape.eval(param).tangent;
    let t_in = shape.eval(param - 1e-12 * p).tangent;
    let v = q - point;
    let tol = 1e-12 * v.norm();
    v.dot(t_in) >= -tol && v.dot(t_out) <= tol
}

/// The common checks of one closest-point answer for a query outside.
fn check_answer(shape: &dyn ConvexShape, q: Vec2, cp: &super::ClosestPoint) {
    let scale = shape.bounding_radius_m();
    let off = q - cp.boundary.point;
    assert!((off.norm() - cp.signed_distance_m.abs()).abs() <= 1e-12 * scale);
    assert!(cp.param >= 0.0 && cp.param < shape.period());
    let at = shape.eval(cp.param);
    assert!(
        (at.point - cp.boundary.point).norm() <= 1e-12 * scale,
        "point is not eval(param): {q:?} {cp:?} {at:?}"
    );
    if cp.corner.is_some() {
        assert!(
            in_corner_cone(shape, cp.param, cp.boundary.point, q),
            "{q:?} not in cone"
        );
        assert_eq!(cp.boundary.curvature_per_m, 0.0);
        assert_eq!(cp.boundary.inward_normal, cp.boundary.tangent.perp());
    } else {
        assert!(
            off.cross(cp.boundary.inward_normal).abs() <= 1e-9 * off.norm().max(1e-300),
            "offset not along the normal for {q:?}: {cp:?}"
        );
    }
}

/// Query points on the outward normals of boundary points at distances 1e-4 R … 2R: the answer
/// is the foot point, with or without a hint.
fn check_closest_on_normals(shape: &dyn ConvexShape, joints: &[f64]) {
    let p = shape.period();
    let scale = shape.bounding_radius_m();
    let mut params: Vec<f64> = (0..97).map(|i| p * (f64::from(i) + 0.21) / 97.0).collect();
    params.extend_from_slice(joints);
    for &u in &params {
        let b = shape.eval(u);
        for d in [1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0, 2.0] {
            let q = b.point - b.inward_normal * (d * scale);
            for hint in [
                None,
                Some(u + 0.01 * p),
                Some(u - 0.02 * p),
                Some(u + 0.5 * p),
            ] {
                let cp = shape.closest_point(q, hint);
                check_answer(shape, q, &cp);
                assert!(
                    (cp.signed_distance_m - d * scale).abs() <= 1e-10 * scale,
                    "distance {} vs {} at u={u} hint={hint:?}",
                    cp.signed_distance_m,
                    d * scale
                );
                assert!(
                    (cp.boundary.point - b.point).norm() <= 1e-9 * scale,
                    "foot point {:?} vs {:?} at u={u}, d={d}, hint={hint:?}",
                    cp.boundary.point,
                    b.point
                );
                if cp.corner.is_none() {
                    assert!(
                        param_gap(shape, cp.param, u) <= 1e-8 * p,
                        "param {} vs {u}",
                        cp.param
                    );
                }
            }
        }
    }
}

/// Dense boundary samples for brute-force minima.
fn dense(shape: &dyn ConvexShape) -> Vec<Vec2> {
    let p = shape.period();
    (0..6000)
        .map(|i| shape.eval(p * f64::from(i) / 6000.0).point)
        .collect()
}

fn brute_min(samples: &[Vec2], q: Vec2) -> f64 {
    samples
        .iter()
        .map(|s| (*s - q).norm())
        .fold(f64::INFINITY, f64::min)
}

/// Rings of query points around the shape, all angles: the answer is the global minimiser
/// (never worse than a dense brute force) with and without hints.
fn check_closest_on_rings(shape: &dyn ConvexShape) {
    let p = shape.period();
    let scale = shape.bounding_radius_m();
    let samples = dense(shape);
    for f in [1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0, 2.0] {
        for k in 0..180 {
            let q = Vec2::from_angle(2.0 * PI * (f64::from(k) + 0.5) / 180.0) * (scale * (1.0 + f));
            let cp = shape.closest_point(q, None);
            check_answer(shape, q, &cp);
            assert!(cp.signed_distance_m > 0.0);
            // The same answer with the normal's angle, which agrees with atan2 of the normal.
            let (with_angle, angle) = shape.closest_point_and_normal_angle(q, None);
            assert_eq!(with_angle, cp);
            let diff = crate::math::wrap_angle(angle - cp.boundary.inward_normal.angle());
            assert!(diff.abs() <= 1e-14, "{q:?}: normal angle off by {diff:e}");
            assert!(
                angle > -PI - 1e-15 && angle <= PI + 1e-15,
                "{q:?}: angle {angle}"
            );
            let brute = brute_min(&samples, q);
            assert!(
                cp.signed_distance_m <= brute + 1e-9 * scale,
                "{q:?}: {} > brute force {brute}",
                cp.signed_distance_m
            );
            for hint in [
                cp.param + 0.003 * p,
                cp.param - 0.05 * p,
                cp.param + 0.4 * p,
            ] {
                let other = shape.closest_point(q, Some(hint));
                assert!(
                    (other.boundary.point - cp.boundary.point).norm() <= 1e-10 * scale,
                    "hint {hint} changes the answer for {q:?}"
                );
                assert!((other.signed_distance_m - cp.signed_distance_m).abs() <= 1e-12 * scale);
                assert_eq!(other.corner, cp.corner);
            }
        }
    }
}

/// Points inside have negative signed distance whose magnitude is the distance to the nearest
/// boundary point.
fn check_inside(shape: &dyn ConvexShape) {
    let p = shape.period();
    let scale = shape.bounding_radius_m();
    let samples = dense(shape);
    let centroid = samples.iter().fold(Vec2::ZERO, |a, s| a + *s) / (samples.len() as f64);
    for i in 0..60 {
        let u = p * (f64::from(i) + 0.5) / 60.0;
        let b = shape.eval(u).point;
        for lambda in [0.0, 0.2, 0.6, 0.9, 0.99, 0.9999] {
            let q = centroid + (b - centroid) * lambda;
            for hint in [None, Some(u)] {
                let cp = shape.closest_point(q, hint);
                assert!(cp.signed_distance_m < 0.0, "{q:?} inside but {cp:?}");
                let brute = brute_min(&samples, q);
                assert!(
                    -cp.signed_distance_m <= brute + 1e-9 * scale,
                    "{q:?}: {} vs brute {brute}",
                    -cp.signed_distance_m
                );
                assert!(
                    ((q - cp.boundary.point).norm() + cp.signed_distance_m).abs() <= 1e-12 * scale
                );
            }
        }
    }
}

/// Non-finite or huge inputs never panic.
fn check_no_panic(shape: &dyn ConvexShape) {
    for u in [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        -0.0,
        5e-324,
    ] {
        let _ = shape.eval(u);
        let _ = shape.arc_length(u);
        let _ = shape.closest_point(Vec2::new(1.0, 1.0), Some(u));
    }
    let _ = shape.closest_point(Vec2::new(f64::NAN, 0.0), None);
    let _ = shape.closest_point(Vec2::new(f64::INFINITY, 0.0), Some(0.1));
    let _ = shape.closest_point(Vec2::new(1e300, -1e300), None);
    let b = shape.eval(-1e-3 * shape.period());
    assert!(b.point.is_finite());
}
