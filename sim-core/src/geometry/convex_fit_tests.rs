//! Tests of the convex fit: the hull, the smoothed shape's convexity, its distance to the input points, its area moments against closed forms, and the pockets of non-convex contours.

use super::*;
use crate::geometry::tests_common as common;
use crate::math::PI;

fn ring(n: u32, centre: Vec2, r: f64) -> Vec<Vec2> {
    (0..n)
        .map(|k| centre + Vec2::from_angle(2.0 * PI * f64::from(k) / f64::from(n)) * r)
        .collect()
}

/// A deterministic pseudo-random sequence in [0, 1) (no dependency on the rng's stream).
fn uniform(k: u32) -> f64 {
    let x = libm::sin(f64::from(k) * 12.9898 + 78.233) * 43_758.545_3;
    x - libm::floor(x)
}

/// The square of side `s` centred at `c`, counter-clockwise, with its edge midpoints.
fn square(c: Vec2, s: f64) -> Vec<Vec2> {
    let h = s / 2.0;
    [
        [-h, -h],
        [0.0, -h],
        [h, -h],
        [h, 0.0],
        [h, h],
        [0.0, h],
        [-h, h],
        [-h, 0.0],
    ]
    .iter()
    .map(|&[x, y]| c + Vec2::new(x, y))
    .collect()
}

/// Samples the boundary: the curvature is finite, ≥ 0 and at most `1/min r`; the tangent
/// turns left everywhere.
fn assert_convex_and_bounded(shape: &RoundedPolygon) {
    let min_r = shape
        .fillet_radii_m()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(min_r > 0.0, "every hull vertex is rounded");
    let p = shape.period();
    let mut prev = shape.eval(0.0).tangent;
    for i in 1..=4000 {
        let b = shape.eval(p * f64::from(i) / 4000.0);
        assert!(b.curvature_per_m.is_finite() && b.curvature_per_m >= 0.0);
        assert!(b.curvature_per_m <= (1.0 + 1e-12) / min_r);
        assert!(prev.cross(b.tangent) >= -1e-15, "turns right at sample {i}");
        prev = b.tangent;
    }
}

#[test]
fn hull_holds_every_point_and_is_strictly_convex() {
    let points: Vec<Vec2> = (0..300)
        .map(|k| Vec2::new(uniform(2 * k) - 0.5, uniform(2 * k + 1) - 0.5) * 0.1)
        .collect();
    let hull = convex_hull(&points).unwrap();
    let h = hull.len();
    assert!((3..300).contains(&h));
    let at = |k: usize| points[hull[k % h]];
    for k in 0..h {
        let (a, b, c) = (at(k), at(k + 1), at(k + 2));
        assert!(
            (b - a).cross(c - b) > 0.0,
            "hull vertex {} is a left turn",
            k + 1
        );
        let lid = (b - a) / (b - a).norm();
        for p in &points {
            assert!(lid.cross(*p - a) >= -1e-17, "{p:?} outside edge {k}");
        }
    }
    // Collinear and repeated points are dropped: the square's midpoints and a doubled corner.
    let mut sq = square(Vec2::ZERO, 0.04);
    sq.insert(3, sq[2]);
    let hull = convex_hull(&sq).unwrap();
    assert_eq!(hull.len(), 4, "{hull:?}");
    for i in hull {
        assert!((sq[i].x.abs() - 0.02).abs() < 1e-15 && (sq[i].y.abs() - 0.02).abs() < 1e-15);
    }
}

#[test]
fn a_square_gets_fillets_that_pass_its_corners_at_the_tolerance() {
    // Corners turn by 90°: r = tol cos45° / (1 − cos45°) = tol (1 + √2); the arc passes the
    // corner at r (√2 − 1) = tol.
    let (c, s, tol) = (Vec2::new(0.3, -0.1), 0.04, 1e-3);
    let fit = fit_convex(&square(c, s), tol).unwrap();
    assert!(fit.is_convex());
    let r = tol * (1.0 + libm::sqrt(2.0));
    for &ri in fit.shape.fillet_radii_m() {
        assert!((ri - r).abs() <= 1e-15, "{ri} against {r}");
    }
    for p in square(c, s) {
        let d = fit.shape.closest_point(p, None).signed_distance_m;
        let corner = (p - c).x.abs() > 0.01 && (p - c).y.abs() > 0.01;
        let want = if corner { tol } else { 0.0 };
        assert!((d - want).abs() <= 1e-15, "{p:?}: {d} against {want}");
    }
    // Area moments against the closed form of a rounded square: A = s² − (4 − π) r², the
    // centroid at the square's centre, and the polar moment s⁴/6 minus the four corner pieces
    // (computed from the four cut-out corners: a square r² minus a quarter disk each; the
    // closed form's cancellation leaves ~4e-12 of it).
    let m = fit.shape.area_moments();
    let area = s * s - (4.0 - PI) * r * r;
    assert!(
        (m.area_m2 - area).abs() <= 1e-13 * area,
        "{} {area}",
        m.area_m2
    );
    assert!((m.centroid_m - c).norm() <= 1e-14);
    // One cut-out corner piece, placed at the corner (h, h) with h = s/2: the r × r square at
    // [h − r, h]² minus the quarter disk centred at (h − r, h − r); its polar moment about the
    // centre, by the parallel axis theorem on both parts.
    let h = s / 2.0;
    let sq_j = r * r * r * r / 6.0 + r * r * 2.0 * (h - r / 2.0) * (h - r / 2.0);
    let q = 4.0 / (3.0 * PI) * r; // the quarter disk's centroid offset along each axis
    let qa = PI * r * r / 4.0;
    let q_j_own = PI * r * r * r * r / 8.0 - qa * 2.0 * q * q;
    let q_j = q_j_own + qa * 2.0 * (h - r + q) * (h - r + q);
    let polar = s * s * s * s / 6.0 - 4.0 * (sq_j - q_j);
    assert!(
        (m.polar_moment_m4 - polar).abs() <= 1e-11 * polar,
        "{} {polar}",
        m.polar_moment_m4
    );
    let centred = fit.centred_shape().unwrap();
    let cm = centred.area_moments();
    // The quadrature's 1e-13 relative, of a centroid 0.3 m off.
    assert!(cm.centroid_m.norm() <= 1e-13, "{:?}", cm.centroid_m);
    assert!((cm.area_m2 - m.area_m2).abs() <= 1e-13 * area);
    assert_convex_and_bounded(&fit.shape);
    common::check_all(&centred, &centred.piecewise().joints());
}

#[test]
fn a_dense_noisy_circle_is_convex_within_the_tolerance_and_close_to_the_circle() {
    // A hand-drawn circle: 200 points with radial noise ±0.2 mm on R = 30 mm, tolerance 0.6 mm.
    let (r, noise, tol) = (0.03, 2e-4, 6e-4);
    let points: Vec<Vec2> = (0..200_u32)
        .map(|k| {
            let a = 2.0 * PI * f64::from(k) / 200.0;
            Vec2::from_angle(a) * (r + noise * (2.0 * uniform(k) - 1.0))
        })
        .collect();
    let fit = fit_convex(&points, tol).unwrap();
    assert!(fit.is_convex(), "{:?}", fit.concavities);
    assert_convex_and_bounded(&fit.shape);
    for (i, p) in points.iter().enumerate() {
        let d = fit.shape.closest_point(*p, None).signed_distance_m.abs();
        assert!(d <= 2.0 * noise + tol, "point {i}: {d}");
    }
    for &i in &fit.hull {
        let d = fit.shape.closest_point(points[i], None).signed_distance_m;
        assert!(
            (0.0..=tol * (1.0 + 1e-12)).contains(&d),
            "hull point {i}: {d}"
        );
    }
    // The area is the circle's to within the noise band: |A − πR²| ≤ 2πR · 2·noise.
    let m = fit.shape.area_moments();
    assert!((m.area_m2 - PI * r * r).abs() <= 2.0 * PI * r * 2.0 * noise);
    // The smooth shape is a valid boundary for the contact stage.
    let centred = fit.centred_shape().unwrap();
    common::check_all(&centred, &centred.piecewise().joints());
}

#[test]
fn pockets_are_reported_where_the_contour_leaves_its_hull() {
    // A circle of 24 points with point 5 pushed 40 % inward and points 15–16 10 % inward.
    let r = 0.05;
    let mut points = ring(24, Vec2::ZERO, r);
    points[5] = points[5] * 0.6;
    points[15] = points[15] * 0.9;
    points[16] = points[16] * 0.9;
    let tol = 1e-3;
    let fit = fit_convex(&points, tol).unwrap();
    assert!(!fit.is_convex());
    assert_eq!(fit.concavities.len(), 2, "{:?}", fit.concavities);
    let [a, b] = [fit.concavities[0], fit.concavities[1]];
    assert_eq!((a.from_point, a.deepest_point, a.to_point), (4, 5, 6));
    assert_eq!(b.from_point, 14);
    assert_eq!(b.to_point, 17);
    assert!(b.deepest_point == 15 || b.deepest_point == 16);
    // Depth of point 5 below the lid from point 4 to point 6: R cos(15°) − 0.6 R.
    let depth = r * libm::cos(PI / 12.0) - 0.6 * r;
    assert!((a.depth_m - depth).abs() <= 1e-15, "{} {depth}", a.depth_m);
    // The hull skips the dents; the same contour clockwise gives the same pockets (input
    // indices), from the other end.
    assert!(!fit.hull.contains(&5) && !fit.hull.contains(&15));
    let reversed: Vec<Vec2> = points.iter().rev().copied().collect();
    let back = fit_convex(&reversed, tol).unwrap();
    let mut deepest: Vec<usize> = back
        .concavities
        .iter()
        .map(|c| 23 - c.deepest_point)
        .collect();
    deepest.sort_unstable();
    assert_eq!(deepest[0], 5);
    assert_eq!(
        back.shape.area_moments().area_m2,
        fit.shape.area_moments().area_m2
    );
    // A shallower dent than the tolerance is no pocket.
    let mut slight = ring(24, Vec2::ZERO, r);
    slight[5] = slight[5] * (1.0 - 0.5 * tol / r);
    assert!(fit_convex(&slight, tol).unwrap().is_convex());
}

#[test]
fn errors_name_the_field_and_the_reason() {
    let pts = ring(6, Vec2::ZERO, 0.05);
    let cases: [(Vec<Vec2>, f64, &str); 6] = [
        (
            pts[..2].to_vec(),
            1e-3,
            "points: needs at least 3 points, got 2",
        ),
        (
            vec![Vec2::ZERO, Vec2::new(0.01, 0.01), Vec2::new(0.03, 0.03)],
            1e-3,
            "points: the points lie on one line",
        ),
        (
            vec![Vec2::new(0.1, 0.1); 5],
            1e-3,
            "points: the points lie on one line",
        ),
        (
            vec![Vec2::ZERO, Vec2::new(f64::NAN, 0.0), Vec2::new(0.0, 1.0)],
            1e-3,
            "points[1]: coordinates must be finite",
        ),
        (pts.clone(), 0.0, "tolerance_m: must be > 0, got 0"),
        (
            pts.clone(),
            f64::INFINITY,
            "tolerance_m: must be finite, got inf",
        ),
    ];
    for (points, tol, says) in cases {
        let e = fit_convex(&points, tol).unwrap_err();
        assert!(e.to_string().starts_with(says), "{e}");
    }
    assert!(
        (default_tolerance_m(&pts) - 0.01 * libm::sqrt(0.1 * 0.1 + 0.1 * 0.1 * 0.75)).abs() < 1e-15
    );
}
