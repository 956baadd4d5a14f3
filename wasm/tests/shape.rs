//! The shape bindings called natively (the API JS calls): `importShape` of a fixture is
//! grasplab-import's report of the same bytes, `fitContour` of flat coordinates is the fit of
//! those points, and the refusals name the file's part or the field.
#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

use grasplab_import::ShapeReport;
use grasplab_wasm::{fit_contour, import_shape};
use serde_json::Value;
use sim_core::math::Vec2;

fn fixture(name: &str) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/shapes")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).expect("the report is JSON")
}

#[test]
fn import_shape_is_the_importers_report_of_the_same_bytes() {
    for name in ["egg.svg", "rounded.csv", "notched.csv"] {
        let bytes = fixture(name);
        let page = json(&import_shape(name, &bytes, None).expect("imported"));
        let core = grasplab_import::import(name, &bytes, None).expect("imported");
        assert_eq!(page, json(&core.to_json()), "{name}");
        assert_eq!(page["convex"], name != "notched.csv", "{name}");
    }
    let small = import_shape("egg.svg", &fixture("egg.svg"), Some(1e-5)).expect("imported");
    assert_eq!(json(&small)["tolerance_m"], 1e-5);
}

#[test]
fn fit_contour_fits_the_flat_points_and_marks_the_pockets() {
    // A 40 mm square with its top edge pushed 10 mm in at the middle: one pocket.
    let flat = [
        -0.02, -0.02, 0.02, -0.02, 0.02, 0.02, 0.0, 0.01, -0.02, 0.02,
    ];
    let page = json(&fit_contour(&flat, None).expect("fitted"));
    let points: Vec<Vec2> = flat
        .chunks_exact(2)
        .map(|c| Vec2::new(c[0], c[1]))
        .collect();
    let core = ShapeReport::fit(&points, None).expect("fitted");
    assert_eq!(page, json(&core.to_json()));
    assert_eq!(page["convex"], false);
    assert_eq!(page["pockets"][0]["deepest_point"], 3);
    assert_eq!(page["hull"].as_array().map(Vec::len), Some(4));
}

#[test]
fn refusals_name_the_part_or_the_field() {
    let odd = fit_contour(&[0.0, 0.0, 1.0], None).expect_err("odd");
    assert_eq!(odd.0, "points: needs x and y per point, got 3 numbers");
    let line = fit_contour(&[0.0, 0.0, 0.01, 0.01, 0.02, 0.02], None).expect_err("collinear");
    assert!(
        line.0.starts_with("points: the points lie on one line"),
        "{}",
        line.0
    );
    let broken = import_shape("broken.csv", &fixture("broken.csv"), None).expect_err("broken");
    assert_eq!(
        broken.0,
        "broken.csv line 4: y_m is not a finite number: `0.0O5`"
    );
    let open = import_shape("open.svg", &fixture("open.svg"), None).expect_err("open");
    assert!(open.0.starts_with("open.svg: no closed path"), "{}", open.0);
}
