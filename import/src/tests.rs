//! The importer on small documents: units and orientation of an SVG, the first closed path, the CSV's errors by line, the fit's shape and pockets.

use super::*;
use sim_core::geometry::{ConvexShape, RoundedPolygon};
use sim_core::math::PI;
use sim_core::scenario::{FilletRadii, ShapeConfig};

fn polygon(report: &ShapeReport) -> RoundedPolygon {
    let ShapeConfig::RoundedPolygon(p) = &report.shape else {
        panic!("not a rounded polygon: {:?}", report.shape);
    };
    let Some(FilletRadii::Each(radii)) = &p.fillet_radii_m else {
        panic!("no per-vertex fillets");
    };
    let vertices: Vec<Vec2> = p.vertices_m.iter().map(|&[x, y]| Vec2::new(x, y)).collect();
    RoundedPolygon::new(&vertices, radii).unwrap()
}

const SQUARE_MM: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" width="50mm" height="50mm" viewBox="0 0 50 50">
  <path d="M 5 5 L 45 5" stroke="black"/>
  <g transform="translate(10 0)">
    <rect x="0" y="10" width="30" height="20" fill="grey"/>
  </g>
</svg>"#;

#[test]
fn svg_user_units_become_metres_with_y_up() {
    // viewBox 50 units over 50 mm: a unit is 1 mm. The open path is skipped; the rect is the
    // first closed one, moved 10 mm right by its group.
    let contour = read_contour("square.svg", SQUARE_MM.as_bytes()).unwrap();
    assert_eq!(contour.len(), 4, "{contour:?}");
    let (mut lo, mut hi) = (Vec2::new(1.0, 1.0), Vec2::new(-1.0, -1.0));
    for p in &contour {
        lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    // usvg keeps coordinates and transforms in f32: 6e-8 relative at most, 2.4e-9 m here.
    for (got, want) in [(lo.x, 0.010), (hi.x, 0.040), (lo.y, -0.030), (hi.y, -0.010)] {
        assert!((got - want).abs() <= 2.4e-9, "{got} against {want}");
    }
    // A 30 × 20 mm rectangle; corners turn by 90°, so r = tol (1 + √2) and
    // A = 30·20 mm² − (4 − π) r².
    let report = import("square.svg", SQUARE_MM.as_bytes(), Some(1e-3)).unwrap();
    assert!(report.convex);
    let shape = polygon(&report);
    let r = 1e-3 * (1.0 + core::f64::consts::SQRT_2);
    let m = shape.area_moments();
    let area = 0.03 * 0.02 - (4.0 - PI) * r * r;
    assert!(
        (m.area_m2 - area).abs() <= 2e-7 * area,
        "{} {area}",
        m.area_m2
    );
    assert!(m.centroid_m.norm() <= 1e-15, "centred: {:?}", m.centroid_m);
    assert!((report.centroid_m[0] - 0.025).abs() <= 2.4e-9);
    assert!((report.centroid_m[1] + 0.020).abs() <= 2.4e-9);
    assert!((report.min_fillet_radius_m - r).abs() <= 1e-9 * r);
}

#[test]
fn svg_without_units_is_in_css_pixels_and_curves_are_flattened() {
    // No width/height: the viewBox is the size, one unit a CSS pixel (0.2646 mm).
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 200 200">
        <circle cx="100" cy="100" r="75.590551" fill="red"/></svg>"#;
    let contour = read_contour("c.svg", svg.as_bytes()).unwrap();
    // usvg draws a circle with four cubic arcs.
    assert_eq!(contour.len(), 4 * svg::POINTS_PER_CURVE as usize);
    let centre = Vec2::new(100.0, -100.0) * svg::METRES_PER_PX;
    for p in &contour {
        // 75.590551 px = 20 mm; a cubic quarter arc deviates by 2.7e-4 of the radius at most.
        assert!(((*p - centre).norm() - 0.02).abs() <= 0.02 * 3e-4, "{p:?}");
    }
    let report = import("c.svg", svg.as_bytes(), None).unwrap();
    assert!(report.convex, "{:?}", report.pockets);
    let m = polygon(&report).area_moments();
    assert!(
        (m.area_m2 - PI * 4e-4).abs() <= 0.01 * PI * 4e-4,
        "{}",
        m.area_m2
    );
}

#[test]
fn svg_errors_name_the_file_and_the_reason() {
    let cases = [
        ("<svg", "bad.svg: not a valid SVG document"),
        (
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 9 9"><path d="M1 1 L5 5 L1 5" stroke="red"/></svg>"#,
            "open.svg: no closed path",
        ),
        (
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 9 9"><path d="M1 1 L5 5 L3 3 Z" fill="red"/></svg>"#,
            "flat.svg: points: the points lie on one line",
        ),
    ];
    for (name, (text, says)) in ["bad.svg", "open.svg", "flat.svg"].iter().zip(cases) {
        let e = import(name, text.as_bytes(), None).unwrap_err();
        assert!(e.to_string().starts_with(says), "{e}");
    }
}

#[test]
fn csv_points_and_their_errors_by_line() {
    let good = "x_m,y_m\n0.02,0\n0,0.02\n\n-0.02,0\n0,-0.02\n0.02,0\n";
    let contour = read_contour("d.csv", good.as_bytes()).unwrap();
    assert_eq!(contour.len(), 4, "the closing repeat is dropped");
    assert_eq!(contour[2], Vec2::new(-0.02, 0.0));
    // Without an ending the first byte decides.
    assert_eq!(Format::of("points", good.as_bytes()), Format::Csv);
    assert_eq!(Format::of("drawing", b"  <svg/>"), Format::Svg);
    let cases = [
        (
            "x,y\n1,2\n",
            "e.csv line 1: the header must be `x_m,y_m`, got `x,y`",
        ),
        (
            "x_m,y_m\n0,0\n1,abc\n",
            "e.csv line 3: y_m is not a finite number: `abc`",
        ),
        (
            "x_m,y_m\n0,0\nNaN,1\n",
            "e.csv line 3: x_m is not a finite number: `NaN`",
        ),
        (
            "x_m,y_m\n0,0\n1,2,3\n",
            "e.csv line 3: needs 2 values (x_m,y_m), got 3",
        ),
        (
            "x_m,y_m\n0,0\n1,0\n",
            "e.csv: points: needs at least 3 points, got 2",
        ),
    ];
    for (text, says) in cases {
        let e = import("e.csv", text.as_bytes(), None).unwrap_err();
        assert_eq!(e.to_string(), says);
    }
    let e = import("e.csv", b"x_m,y_m\n\xff,1\n", None).unwrap_err();
    assert_eq!(e.to_string(), "e.csv: not UTF-8 text (byte 8)");
}

#[test]
fn a_non_convex_contour_reports_its_pockets_and_offers_the_hull() {
    // A 40 mm square with a 10 mm deep notch in the middle of its top edge.
    let text = "x_m,y_m\n-0.02,-0.02\n0.02,-0.02\n0.02,0.02\n0.005,0.02\n0,0.01\n-0.005,0.02\n-0.02,0.02\n";
    let report = import("notch.csv", text.as_bytes(), Some(5e-4)).unwrap();
    assert!(!report.convex);
    assert_eq!(report.pockets.len(), 1);
    let p = &report.pockets[0];
    assert_eq!((p.from_point, p.deepest_point, p.to_point), (2, 4, 6));
    assert!((p.depth_m - 0.01).abs() <= 1e-15);
    assert_eq!(p.deepest_m, [0.0, 0.01]);
    let e = report.require_convex("notch.csv").unwrap_err().to_string();
    assert!(
        e.starts_with("notch.csv: the contour is not convex: points 2 to 6 dip 10.000 mm inside the hull (deepest: point 4 at (0.0000, 0.0100) m); use its convex hull"),
        "{e}"
    );
    // The hull is the square: the notch's points are not on it.
    assert_eq!(report.hull.len(), 4);
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    assert_eq!(json["pockets"][0]["deepest_point"], 4);
    assert_eq!(json["shape"]["type"], "rounded_polygon");
}
